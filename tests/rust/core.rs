//! Integration tests of the pure core against independent numbers: MODEL.md's
//! reference solution, conservation laws and closed forms.
use shoulderfire::models::device::Gas;
use shoulderfire::models::params::N_PARAMS;
use shoulderfire::solve::batch::{run_batch_with_threads, BatchInput, BatchOutput};
use shoulderfire::solve::simulate::solve_into;
use shoulderfire::{solve, Burst, Gravity, Options, Params, Planar, PulseShape, SolveConfig, Status, Summary};

fn tight() -> SolveConfig {
    SolveConfig { opts: Options { rtol: 1e-10, atol: 1e-13, ..Options::default() }, ..SolveConfig::default() }
}

#[test]
fn defaults_reproduce_model_md_reference() {
    // MODEL.md: theta(0.3 s) = 8.49368e-3 rad; min (x - X0) = -30.58 mm.
    let (s, _) = solve(&Params::default(), &Burst::default(), &tight()).unwrap();
    assert_eq!(s.status, Status::Success);
    assert!((s.theta_end - 8.49368e-3).abs() < 1e-8, "theta_end {}", s.theta_end);
    assert!((s.peak_recoil - 30.58e-3).abs() < 0.01e-3, "peak recoil {}", s.peak_recoil);
}

/// The worst energy drift of a free (unforced) solve by the scalar integrator with pair T.
fn energy_drift<T: shoulderfire::method::tableau::Tableau>(model: &Planar, y0: shoulderfire::PlanarState) -> f64 {
    let e0 = model.energy(&y0);
    let mut y = y0;
    let mut worst: f64 = 0.0;
    let mut solver =
        shoulderfire::method::rk::Solver::<T>::new(Options { rtol: 1e-11, atol: 1e-13, ..Options::default() });
    let mut obs = |step: &shoulderfire::method::rk::Step<'_, 4>| {
        worst = worst.max((model.energy(step.y_new) - e0).abs());
        // The dense output between the step's ends keeps the energy too.
        let mid = step.eval(0.5 * (step.t_old + step.t_new));
        worst = worst.max((model.energy(&mid) - e0).abs());
        std::ops::ControlFlow::Continue(())
    };
    let (st, _) =
        solver.integrate_segment(|_t, y| model.rhs(Gas::axial(0.0).into(), y), 0.0, 2.0, &mut y, None, Some(&mut obs));
    assert_eq!(st, Status::Success, "{}", T::NAME);
    worst
}

#[test]
fn energy_is_conserved_without_damping_or_shots() {
    use shoulderfire::method::rk::Dopri5;
    use shoulderfire::method::tableau::{Dop853, Dopri5 as P5, Tableau};
    for gravity in [Gravity::Compensated, Gravity::Raw, Gravity::Off] {
        let p = Params { c1: 0.0, c2: 0.0, theta0: 0.05, ..Params::default() };
        let model = Planar::new(&p, gravity).unwrap();
        // Start away from rest, so there is motion whose energy must be kept.
        let y0 = model.initial_state() + shoulderfire::PlanarState::new(0.01, 0.05, 0.5, 0.3);
        let ke0 = model.kinetic_energy(&y0);
        for (name, worst) in
            [(P5::NAME, energy_drift::<P5>(&model, y0)), (Dop853::NAME, energy_drift::<Dop853>(&model, y0))]
        {
            assert!(worst / ke0 < 1e-8, "{name} {gravity:?}: energy drift {worst} of {ke0}");
        }
        // And damping does dissipate: the check can fail.
        let damped = Planar::new(&Params { theta0: 0.05, ..Params::default() }, gravity).unwrap();
        let mut yd = damped.initial_state() + shoulderfire::PlanarState::new(0.01, 0.05, 0.5, 0.3);
        let e0d = damped.energy(&yd);
        Dopri5::new(Options::default()).integrate_segment(
            |_t, y| damped.rhs(Gas::axial(0.0).into(), y),
            0.0,
            0.5,
            &mut yd,
            None,
            None,
        );
        assert!(damped.energy(&yd) < e0d - 0.1 * ke0);
    }
}

#[test]
fn one_pulse_changes_momentum_by_its_impulse() {
    // Springs, dampers and gravity off: the only force on the weapon along the bore is
    // the pulse, and with theta fixed by inertia coupling the total linear momentum
    // along x_a is M_A x_dot - M_A delta theta_dot = -J (generalized momentum p_x).
    for shape in [PulseShape::Rectangular, PulseShape::HalfSine, PulseShape::Triangular, PulseShape::BoreExp] {
        let p = Params { k1: 0.0, k2: 0.0, c1: 0.0, c2: 0.0, g: 0.0, ..Params::default() };
        let burst = Burst { rounds: 1, impulse: 6.0, shape: shape.clone(), ..Burst::default() };
        let cfg = SolveConfig { t_end: 0.01, gravity: Gravity::Off, ..tight() };
        let (s, _) = solve(&p, &burst, &cfg).unwrap();
        // p_x = dT/dx_dot = M_A x_dot - M_A delta theta_dot; dp_x/dt = -F + M_A x theta_dot^2.
        let px = p.ma * s.y_end[2] - p.ma * p.delta * s.y_end[3];
        // The centrifugal term is tiny but not zero: bound it instead of ignoring it.
        assert!((px + 6.0).abs() < 1e-4, "{shape:?}: p_x = {px}");
        // Angular momentum about O: dp_theta/dt = F delta' exactly (no x-coupling in it),
        // so p_theta = J delta' after the pulse.
        let model = Planar::new(&p, Gravity::Off).unwrap();
        let m = model.mass_matrix(s.y_end[0]);
        let ptheta = m[(1, 0)] * s.y_end[2] + m[(1, 1)] * s.y_end[3];
        assert!((ptheta - 6.0 * p.delta_p).abs() < 1e-9, "{shape:?}: p_theta = {ptheta}");
    }
}

#[test]
fn late_short_pulse_is_not_stepped_over() {
    // Two 0.1 ms shots at 240 rpm: the second starts at t = 0.25 s, after 0.25 s in
    // which the controller has grown its step far beyond 0.1 ms. Across the pulse the
    // generalized momentum p_x must drop by the impulse J, up to the spring and damper
    // forces integrated over 0.1 ms (a few 0.01 N s).
    let burst =
        Burst { rounds: 2, duration: 1e-4, barrel_time: 5e-5, impulse: 6.0, rate_rpm: 240.0, ..Burst::default() };
    let cfg = SolveConfig::default();
    let p = Params::default();
    let model = Planar::new(&p, cfg.gravity).unwrap();
    let t_eval = [0.25, 0.2501];
    let mut out = [0.0; 8];
    let mut shots = [0.0; 4];
    let mut max_step: f64 = 0.0;
    let mut t_prev = 0.0;
    let s = solve_into(&model, &burst, &cfg, &mut shots, Some((&t_eval, &mut out)), |t, _| {
        if t < 0.25 {
            max_step = max_step.max(t - t_prev);
        }
        t_prev = t;
    });
    assert_eq!(s.status, Status::Success);
    assert!(max_step > 1e-3, "the controller never grew its step ({max_step})");
    let px = |i: usize| p.ma * out[4 * i + 2] - p.ma * p.delta * out[4 * i + 3];
    let dp = px(1) - px(0);
    assert!((dp + 6.0).abs() < 0.1, "p_x changed by {dp} across the late pulse");
}

fn batch_params(n: usize) -> Vec<f64> {
    let mut out = Vec::new();
    for i in 0..n {
        let f = 0.5 + i as f64 / n as f64;
        let p = Params { k1: 2000.0 * f, c2: 64.74 / f, ..Params::default() };
        out.extend_from_slice(&p.to_array());
    }
    out
}

#[test]
fn batch_equals_singles_and_is_thread_independent() {
    let n = 64;
    let params = batch_params(n);
    let burst = Burst::default();
    let input =
        BatchInput { params: &params, burst: &burst, burst_rows: None, cfg: SolveConfig::default(), t_eval: None };
    let run = |threads| {
        let mut sums = vec![Summary::default(); n];
        let mut shots = vec![0.0; n * 3 * 2];
        let mut out = BatchOutput { summaries: &mut sums, shot_angles: &mut shots, samples: None };
        run_batch_with_threads::<Planar, 4>(&input, &mut out, Some(threads)).unwrap();
        (sums, shots)
    };
    let (s1, sh1) = run(1);
    let (s2, sh2) = run(2);
    assert_eq!(s1, s2);
    assert_eq!(
        sh1.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
        sh2.iter().map(|v| v.to_bits()).collect::<Vec<_>>()
    );
    for row in 0..n {
        let p = Params::from_slice(&params[row * N_PARAMS..(row + 1) * N_PARAMS]).unwrap();
        let (single, shots) = solve(&p, &burst, &SolveConfig::default()).unwrap();
        assert_eq!(single, s1[row]);
        let bore: Vec<f64> = sh1[row * 6..row * 6 + 6].iter().step_by(2).copied().collect();
        assert_eq!(shots[..], bore[..]);
    }
}

#[test]
fn a_row_that_cannot_step_leaves_its_neighbours_as_they_are_alone() {
    // A step limit that half the rows reach: each lane that ends there is refilled while its
    // neighbours wait to attempt their step, which they must count once (their summaries,
    // counters included, are those of their single solves).
    let n = 64;
    let params = batch_params(n);
    let burst = Burst { rounds: 6, ..Burst::default() };
    let singles = |cfg: &SolveConfig| -> Vec<Summary> {
        (0..n)
            .map(|row| {
                let p = Params::from_slice(&params[row * N_PARAMS..(row + 1) * N_PARAMS]).unwrap();
                solve(&p, &burst, cfg).unwrap().0
            })
            .collect()
    };
    let cfg = SolveConfig { t_end: Burst::t_end_after(6, burst.rate_rpm), ..SolveConfig::default() };
    let mut steps: Vec<u64> = singles(&cfg).iter().map(|s| s.stats.nsteps).collect();
    steps.sort_unstable();
    let cfg = SolveConfig { opts: Options { max_steps: steps[n / 2], ..cfg.opts }, ..cfg };
    let want = singles(&cfg);
    let failed = want.iter().filter(|s| s.status == Status::MaxStepsReached).count();
    assert!(failed > n / 4 && failed < n, "{failed} of {n} rows reach the limit");
    let input = BatchInput { params: &params, burst: &burst, burst_rows: None, cfg, t_eval: None };
    for threads in [1, 2] {
        let mut sums = vec![Summary::default(); n];
        let mut shots = vec![0.0; n * 6 * 2];
        let mut out = BatchOutput { summaries: &mut sums, shot_angles: &mut shots, samples: None };
        run_batch_with_threads::<Planar, 4>(&input, &mut out, Some(threads)).unwrap();
        for row in 0..n {
            // What a row did (a failed one's values are NaN): its outcome, where it ended,
            // its counters and its state's bits.
            let seen = |s: &Summary| (s.status, s.t_reached.to_bits(), s.stats, s.theta_end.to_bits());
            assert_eq!(seen(&sums[row]), seen(&want[row]), "row {row} on {threads} threads");
        }
    }
}

#[test]
fn bad_rows_report_their_index() {
    let mut params = batch_params(5);
    params[3 * N_PARAMS] = -1.0; // MA of row 3
    let burst = Burst::default();
    let input =
        BatchInput { params: &params, burst: &burst, burst_rows: None, cfg: SolveConfig::default(), t_eval: None };
    let err = input.validate::<Planar, 4>().unwrap_err().to_string();
    assert!(err.contains("row 3") && err.contains("MA"), "{err}");
}

#[test]
fn lane_engine_is_the_scalar_integrator_bit_for_bit() {
    // The batch and single paths run the SIMD lane engine; the generic Dopri5 is the
    // integrator the order/error tests check. Driven segment by segment over the same
    // breakpoints (simulate::solve_scalar), both must give the same bits.
    use shoulderfire::method::rk::Method;
    for method in [Method::Dopri5, Method::Dop853] {
        // A muzzle device too: its segments split at muzzle exit, its forces in the jet.
        let device = shoulderfire::models::device::Device { eta: 0.3, kappa_v: 0.04, kappa_h: 0.02 };
        for (shape, device) in [
            (PulseShape::HalfSine, Default::default()),
            (PulseShape::BoreExp, Default::default()),
            (PulseShape::Triangular, Default::default()),
            (PulseShape::HalfSine, device),
            (PulseShape::BoreExp, device),
        ] {
            let p = Params { k1: 1500.0, theta0: 0.03, ..Params::default() };
            let burst = Burst { shape: shape.clone(), rounds: 4, device, ..Burst::default() };
            let opts = Options { method, ..Options::default() };
            let cfg = SolveConfig { t_end: 0.4, gravity: Gravity::Raw, opts };
            let model = Planar::new(&p, cfg.gravity).unwrap();
            let (st, y, stats) = shoulderfire::solve::simulate::solve_scalar(&model, &burst, &cfg);
            assert_eq!(st, Status::Success);
            let (s, _) = solve(&p, &burst, &cfg).unwrap();
            assert_eq!(
                s.y_end[..4].iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
                y.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
                "{method:?} {shape:?}"
            );
            let steps = |s: shoulderfire::Stats| (s.nsteps, s.naccepted, s.nrejected);
            assert_eq!(steps(s.stats), steps(stats), "{method:?} {shape:?}");
            // The engine's extra work is the dense output at shots and peaks: DOP853 spends
            // three more evaluations on each such step, DOPRI5 none.
            let extra = s.stats.nfev - stats.nfev;
            match method {
                Method::Dopri5 => assert_eq!(extra, 0),
                Method::Dop853 => assert!(extra >= 3 * 4 && extra % 3 == 0, "{extra}"),
            }
        }
    }
}

#[test]
fn a_carried_fsal_stage_keeps_the_bits_and_saves_one_evaluation_a_restart() {
    // solve_scalar starts a segment from the last one's FSAL stage where walk::fsal_carries
    // allows; restarting every segment with its own f(t0, y) must give the same bits and
    // exactly one evaluation more per carried restart. Each later pulse of a half-sine or
    // triangular burst rises from zero after a force-free gap: at least rounds - 1 carry.
    use shoulderfire::method::rk::{Fsal, Method, Solver};
    use shoulderfire::method::tableau::{Dop853, Dopri5, Tableau};
    use shoulderfire::solve::walk::{fsal_carries, SegmentWalk};
    fn restarting<T: Tableau>(
        model: &Planar,
        burst: &Burst,
        cfg: &SolveConfig,
    ) -> (shoulderfire::PlanarState, u64, u64) {
        let (mut y, mut solver, mut walk) = (model.initial_state(), Solver::<T>::new(cfg.opts), SegmentWalk::new(None));
        let (mut carried, mut last) = (0, None);
        let mut carry = None;
        while let Some(seg) = walk.next(burst, cfg.t_end) {
            let piece = seg.coeffs(&burst.device);
            if let (Some(c), Some(old)) = (carry.take(), last) {
                let c: Fsal<4> = c;
                carried += u64::from(fsal_carries(&old, c.t, || piece.gas(seg.t0), false));
            }
            last = Some(piece);
            let f = |t, y: &shoulderfire::PlanarState| model.rhs(piece.gas(t).into(), y);
            let h0 = walk.start_step(&seg, solver.proposed_step());
            // The FSAL stage comes back in `carry` and is only counted, never used.
            let mut fresh = None;
            assert_eq!(
                solver.integrate_segment_carried(f, seg.t0, seg.t1, &mut y, &mut fresh, h0, None).0,
                Status::Success
            );
            carry = fresh;
            let (h, rejected) = solver.first_step();
            walk.learn(&seg, h, rejected);
        }
        (y, solver.stats().nfev, carried)
    }
    let device = shoulderfire::models::device::Device { eta: 0.3, kappa_v: 0.04, kappa_h: 0.02 };
    for method in [Method::Dopri5, Method::Dop853] {
        for (shape, device) in [
            (PulseShape::HalfSine, Default::default()),
            (PulseShape::Triangular, Default::default()),
            (PulseShape::BoreExp, Default::default()),
            (PulseShape::Rectangular, Default::default()),
            (PulseShape::HalfSine, device),
        ] {
            let p = Params { k1: 1500.0, theta0: 0.03, ..Params::default() };
            let burst = Burst { shape: shape.clone(), rounds: 4, device, ..Burst::default() };
            let cfg = SolveConfig { t_end: 0.4, gravity: Gravity::Raw, opts: Options { method, ..Options::default() } };
            let model = Planar::new(&p, cfg.gravity).unwrap();
            let (st, y, stats) = shoulderfire::solve::simulate::solve_scalar(&model, &burst, &cfg);
            assert_eq!(st, Status::Success);
            let (y_fresh, nfev_fresh, carried) = match method {
                Method::Dopri5 => restarting::<Dopri5>(&model, &burst, &cfg),
                Method::Dop853 => restarting::<Dop853>(&model, &burst, &cfg),
            };
            let bits = |v: &shoulderfire::PlanarState| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&y), bits(&y_fresh), "{method:?} {shape:?}");
            assert_eq!(stats.nfev + carried, nfev_fresh, "{method:?} {shape:?}");
            if matches!(shape, PulseShape::HalfSine | PulseShape::Triangular) {
                assert!(carried >= 3, "{method:?} {shape:?}: {carried} carried");
            }
        }
    }
}

#[test]
fn any_lane_count_gives_the_same_bits() {
    use shoulderfire::solve::batch::BatchInput;
    use shoulderfire::solve::lanes::{run_engine, LaneOut, Run};
    let n = 37; // not a multiple of any lane count: lanes go idle at the end
    let mut params = Vec::new();
    for i in 0..n {
        let f = 0.5 + i as f64 / n as f64;
        params.extend_from_slice(&Params { k1: 2000.0 * f, c2: 20.0 + 90.0 * f * f, ..Params::default() }.to_array());
    }
    let burst = Burst::default();
    for method in [shoulderfire::method::rk::Method::Dopri5, shoulderfire::method::rk::Method::Dop853] {
        let cfg = SolveConfig { opts: Options { method, ..Options::default() }, ..SolveConfig::default() };
        let input = BatchInput { params: &params, burst: &burst, burst_rows: None, cfg, t_eval: None };
        let valid = input.validate::<Planar, 4>().unwrap();
        let run = |lanes: usize| {
            let mut sums = vec![Summary::default(); n];
            let mut shots = vec![0.0; n * 3 * 2];
            let out = LaneOut { summaries: &mut sums, shot_angles: &mut shots, samples: None };
            let run = Run {
                rows: &valid,
                range: 0..n,
                cfg: &input.cfg,
                t_eval: &[],
                rounds: 3,
                out,
                on_step: |_, _, _: &_| {},
                poll: || true,
            };
            match lanes {
                1 => assert!(run_engine::<1, 4, _, _, _>(run)),
                2 => assert!(run_engine::<2, 4, _, _, _>(run)),
                4 => assert!(run_engine::<4, 4, _, _, _>(run)),
                _ => assert!(run_engine::<8, 4, _, _, _>(run)),
            }
            (sums, shots.iter().map(|v| v.to_bits()).collect::<Vec<_>>())
        };
        let one = run(1);
        for lanes in [2, 4, 8] {
            assert_eq!(run(lanes), one, "{method:?}, {lanes} lanes");
        }
    }
}

/// theta(t_end), the evaluations and rejections of a planar trajectory driven segment by
/// segment by the scalar DOPRI5 with Hairer's initial-step estimate at every segment start
/// (the rule before segments taught their first steps).
fn always_estimated(model: &Planar, burst: &Burst, cfg: &SolveConfig) -> (f64, u64, u64) {
    let mut y = model.initial_state();
    let mut solver = shoulderfire::method::rk::Dopri5::new(cfg.opts);
    for seg in burst.segments(cfg.t_end) {
        let piece = seg.coeffs(&burst.device);
        let f = |t, y: &shoulderfire::PlanarState| model.rhs(piece.gas(t).into(), y);
        assert_eq!(solver.integrate_segment(f, seg.t0, seg.t1, &mut y, None, None).0, Status::Success);
    }
    (y[1], solver.stats().nfev, solver.stats().nrejected)
}

#[test]
fn taught_first_steps_keep_the_accuracy_with_less_work() {
    // Long bursts over the +-50 % rows: each later pulse starting from the step an earlier
    // one settled on (after Hairer's estimate overshot it) takes fewer evaluations and
    // fewer rejections, for an error against a tight reference no larger than the
    // estimate's everywhere (to a margin for the different step sequence).
    let burst = Burst { rounds: 10, ..Burst::default() };
    let cfg = SolveConfig { t_end: 1.0, ..SolveConfig::default() };
    let reference = SolveConfig { t_end: 1.0, ..tight() };
    let params = batch_params(40);
    let (mut work, mut work_before, mut rejected, mut rejected_before) = (0, 0, 0, 0);
    let (mut worst, mut worst_before): (f64, f64) = (0.0, 0.0);
    for row in params.chunks(N_PARAMS) {
        let p = Params::from_slice(row).unwrap();
        let model = Planar::new(&p, Gravity::Compensated).unwrap();
        let (exact, _) = solve(&p, &burst, &reference).unwrap();
        let (now, _) = solve(&p, &burst, &cfg).unwrap();
        let (before, nfev, nrej) = always_estimated(&model, &burst, &cfg);
        worst = worst.max((now.theta_end - exact.theta_end).abs());
        worst_before = worst_before.max((before - p.theta0 - exact.theta_end).abs());
        work += now.stats.nfev;
        work_before += nfev;
        rejected += now.stats.nrejected;
        rejected_before += nrej;
    }
    assert!(work < work_before, "evaluations {work} against {work_before}");
    assert!(4 * rejected < 3 * rejected_before, "rejections {rejected} against {rejected_before}");
    assert!(worst < 1.5 * worst_before, "worst error {worst:e} against {worst_before:e}");
}
