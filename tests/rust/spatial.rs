//! The spatial model against independent numbers: Lagrange's equations from
//! MODEL.md's kinematics by finite differences, the planar model at e = 0, energy
//! and angular momentum, mirror symmetry, and the closed-form solve against an LU solve
//! of the full 3x3 system.
use nalgebra::{SVector, Vector3};
use shoulderfire::method::rk::{Dopri5, Fsal, Options, Status};
use shoulderfire::models::burst::Burst;
use shoulderfire::models::control::Aim;
use shoulderfire::models::device::Gas;
use shoulderfire::models::dynamics::{Drive, Dynamics};
use shoulderfire::models::spatial::{Spatial, SpatialParams, SpatialState, N_SPATIAL};
use shoulderfire::solve::walk::{fsal_carries, SegmentWalk};
use shoulderfire::{solve, Gravity, Params, SolveConfig, Summary};

type Q = Vector3<f64>;

/// MODEL.md's kinematics: a point (u, v) of the pitch frame in the inertial frame.
fn point(q: &Q, u: f64, v: f64, e: f64) -> Q {
    let (x_, th, ps) = (q[0], q[1], q[2]);
    let _ = x_;
    let local = Q::new(u * th.cos() - v * th.sin(), -e, u * th.sin() + v * th.cos());
    Q::new(ps.cos() * local[0] - ps.sin() * local[1], ps.sin() * local[0] + ps.cos() * local[1], local[2])
}

/// The derivative at 0 of g(s) by the 4th-order central difference with step h.
fn d4<V: std::ops::Sub<Output = V> + std::ops::Mul<f64, Output = V> + Copy>(g: impl Fn(f64) -> V, h: f64) -> V {
    ((g(h) - g(-h)) * 8.0 - (g(2.0 * h) - g(-2.0 * h))) * (1.0 / (12.0 * h))
}

/// T(q, q_dot) from the kinematics (velocities by differences along q_dot).
fn kinetic(p: &SpatialParams, q: &Q, qd: &Q) -> f64 {
    let vel = |u: &dyn Fn(&Q) -> f64, v: f64| {
        d4(
            |s| {
                let z = q + qd * s;
                point(&z, u(&z), v, p.e)
            },
            1e-4,
        )
    };
    let pl = &p.planar;
    let va = vel(&|z: &Q| z[0], pl.delta);
    let vb = vel(&|_: &Q| pl.l0, pl.delta0);
    0.5 * pl.ma * va.norm_squared()
        + 0.5 * pl.mb * vb.norm_squared()
        + 0.5 * (pl.ia + pl.ib) * (qd[1].powi(2) + (qd[2] * q[1].cos()).powi(2))
        + 0.5 * p.it * qd[2].powi(2)
}

/// V(q) with gravity and no preload (gravity mode "raw").
fn potential(p: &SpatialParams, q: &Q) -> f64 {
    let pl = &p.planar;
    let (x, th, ps) = (q[0], q[1], q[2]);
    0.5 * pl.k1 * (x - pl.x0).powi(2)
        + 0.5 * pl.k2 * (th - pl.theta0).powi(2)
        + 0.5 * p.k3 * (ps - p.psi0).powi(2)
        + pl.g * (pl.mb * (pl.l0 * th.sin() + pl.delta0 * th.cos()) + pl.ma * (x * th.sin() + pl.delta * th.cos()))
}

fn split(y: &SpatialState) -> (Q, Q) {
    (Q::new(y[0], y[1], y[2]), Q::new(y[3], y[4], y[5]))
}

#[test]
fn kernel_satisfies_lagranges_equations_of_the_kinematics() {
    // Light springs and dampers and fast motion, so that the velocity (Coriolis,
    // centrifugal) terms carry much of each equation: an error of 1 % in any of them
    // is far above the finite differences' noise (a few 1e-7 of the scale below).
    let planar = Params { theta0: 0.05, k1: 50.0, k2: 5.0, c1: 2.0, c2: 1.0, ..Params::default() };
    let p = SpatialParams { e: 0.07, psi0: 0.02, k3: 3.0, c3: 1.0, planar, ..Default::default() };
    let model = Spatial::new(&p, Gravity::Raw).unwrap();
    for (i, (y, force)) in [
        (SpatialState::from([0.19, 0.13, 0.04, -4.0, 3.0, -5.0]), 0.0),
        (SpatialState::from([0.22, -0.2, -0.1, 2.0, -6.0, 4.0]), 20.0),
        (SpatialState::from([0.205, 0.6, 0.3, -1.2, 2.5, 6.0]), 0.0),
    ]
    .iter()
    .enumerate()
    {
        let force = *force;
        let ydot = model.rhs(Gas::axial(force).into(), y);
        // Generalized momentum dT/dq_dot (T is quadratic in q_dot: a central difference
        // of step 1 is exact), its rate along the motion, and dL/dq.
        let momentum = |y: &SpatialState| {
            let (q, qd) = split(y);
            Q::from_fn(|j, _| {
                let mut a = qd;
                let mut b = qd;
                a[j] += 1.0;
                b[j] -= 1.0;
                (kinetic(&p, &q, &a) - kinetic(&p, &q, &b)) / 2.0
            })
        };
        let dp = d4(|s| momentum(&(y + ydot * s)), 1e-4);
        let (q, qd) = split(y);
        let lag = |z: &Q| kinetic(&p, z, &qd) - potential(&p, z);
        let dl_dq = Q::from_fn(|j, _| d4(|s| lag(&(q + Q::from_fn(|i, _| if i == j { s } else { 0.0 }))), 1e-4));
        let pl = &p.planar;
        let damping = Q::new(pl.c1 * qd[0], pl.c2 * qd[1], p.c3 * qd[2]);
        let gas = Q::new(-force, force * pl.delta_p, -force * p.e * q[1].cos());
        let residual = dp - dl_dq + damping - gas;
        let scale = dp.abs() + dl_dq.abs() + damping.abs() + gas.abs();
        for j in 0..3 {
            assert!(residual[j].abs() < 1e-5 * scale[j], "state {i}, equation {j}: residual {residual}, scale {scale}");
        }
    }
}

#[path = "common/lanes.rs"]
mod lanes;

fn solve_spatial<const L: usize>(models: Vec<Spatial>, burst: &Burst, cfg: &SolveConfig) -> (Vec<Summary>, Vec<f64>) {
    lanes::solve_lanes::<Spatial, L, N_SPATIAL>(&models, burst, cfg)
}

fn tight() -> SolveConfig {
    SolveConfig { opts: Options { rtol: 1e-10, atol: 1e-13, ..Options::default() }, ..SolveConfig::default() }
}

#[test]
fn without_offset_it_is_the_planar_model() {
    // The two integrations take different steps (the error norm averages over 6
    // components, not 4), so compare both converged: at rtol 1e-13 each is within
    // ~1e-13 rad of the exact solution, and with e = 0 the exact solutions coincide.
    let cfg = SolveConfig {
        opts: Options { rtol: 1e-13, atol: 1e-16, max_steps: 10_000_000, ..Options::default() },
        ..SolveConfig::default()
    };
    let burst = Burst::default();
    for planar in [Params::default(), Params { k1: 3000.0, c2: 40.0, theta0: 0.1, ..Params::default() }] {
        let p = SpatialParams { e: 0.0, planar, ..Default::default() };
        let (sp, shots) = solve_spatial::<4>(vec![Spatial::new(&p, cfg.gravity).unwrap()], &burst, &cfg);
        let (pl, pl_shots) = solve(&planar, &burst, &cfg).unwrap();
        assert_eq!(sp[0].status, Status::Success);
        assert!((sp[0].theta_end - pl.theta_end).abs() <= 1e-12, "{} vs {}", sp[0].theta_end, pl.theta_end);
        assert_eq!(sp[0].psi_end, 0.0);
        assert!((sp[0].peak_recoil - pl.peak_recoil).abs() < 1e-12);
        for k in 0..burst.rounds {
            assert_eq!(shots[4 * k], 0.0, "no drift without offset");
            // The vertical angle is theta - theta0 (no yaw): the planar shot angle.
            assert!((shots[4 * k + 1] - pl_shots[k]).abs() < 1e-12, "shot {k}");
        }
    }
}

#[test]
fn energy_is_conserved_without_damping_forcing_and_gravity() {
    let p = SpatialParams {
        c3: 0.0,
        planar: Params { c1: 0.0, c2: 0.0, g: 0.0, ..Params::default() },
        ..Default::default()
    };
    let model = Spatial::new(&p, Gravity::Off).unwrap();
    let mut y = model.initial_state() + SpatialState::from([0.01, 0.05, 0.03, 0.5, 0.3, -0.4]);
    let e0 = model.kinetic_energy(&y) + model.potential_energy(&y);
    let mut worst: f64 = 0.0;
    let mut solver = Dopri5::new(Options { rtol: 1e-11, atol: 1e-13, ..Options::default() });
    let (st, _) = solver.integrate_segment(
        |_t, y| model.rhs(Gas::axial(0.0).into(), y),
        0.0,
        2.0,
        &mut y,
        None,
        Some(&mut |step: &shoulderfire::method::rk::Step<'_, 6>| {
            worst = worst.max((model.kinetic_energy(step.y_new) + model.potential_energy(step.y_new) - e0).abs());
            std::ops::ControlFlow::Continue(())
        }),
    );
    assert_eq!(st, Status::Success);
    assert!(worst < 1e-8 * e0, "energy drift {worst} of {e0}");
}

#[test]
fn a_shot_on_a_free_torso_turns_it_by_the_impulse_moment() {
    // K3 = C3 = 0: nothing but the gas force has a moment about the vertical axis, and T
    // does not depend on psi, so p_psi = dT/dpsi_dot ends at -e * integral F cos(theta) dt
    // = -e J up to cos(theta) during the 3 ms pulse (theta stays below 1 mrad there).
    let p = SpatialParams { k3: 0.0, c3: 0.0, ..Default::default() };
    let model = Spatial::new(&p, Gravity::Compensated).unwrap();
    let burst = Burst { rounds: 1, ..Burst::default() };
    let cfg = SolveConfig { t_end: 0.05, ..tight() };
    let (s, _) = solve_spatial::<1>(vec![model], &burst, &cfg);
    let y = SpatialState::from(s[0].y_end);
    let p_psi = (model.mass_matrix(&y) * Vector3::new(y[3], y[4], y[5]))[2];
    let expect = -p.e * burst.impulse;
    // |1 - cos(theta)| <= theta^2 / 2 with theta at most its value at the pulse's end
    // (the muzzle still rising then).
    let (at_end, _) = solve_spatial::<1>(vec![model], &burst, &SolveConfig { t_end: burst.duration, ..tight() });
    let theta_max = at_end[0].peak_pitch + p.planar.theta0;
    assert!(theta_max > 0.0 && theta_max < 0.01);
    assert!((p_psi - expect).abs() <= expect.abs() * (0.5 * theta_max * theta_max + 1e-9), "p_psi {p_psi} vs {expect}");
}

#[test]
fn mirroring_the_offset_mirrors_the_yaw() {
    let cfg = SolveConfig::default();
    let burst = Burst::default();
    let right = Spatial::new(&SpatialParams::default(), cfg.gravity).unwrap();
    let left = Spatial::new(&SpatialParams { e: -0.05, ..Default::default() }, cfg.gravity).unwrap();
    let (s, shots) = solve_spatial::<4>(vec![right, left], &burst, &cfg);
    assert_eq!(s[0].psi_end, -s[1].psi_end);
    assert_eq!(s[0].theta_end, s[1].theta_end);
    assert_eq!(s[0].peak_yaw, -s[1].peak_yaw);
    assert!(s[0].psi_end != 0.0);
    for k in 0..burst.rounds {
        assert_eq!(shots[4 * k], -shots[4 * burst.rounds + 4 * k]);
        assert_eq!(shots[4 * k + 1], shots[4 * burst.rounds + 4 * k + 1]);
    }
}

#[test]
fn the_lane_engine_is_the_scalar_integrator_bit_for_bit() {
    // Dopri5 (the integrator the order tests check) driven over the same segments, each
    // starting from the first step an earlier like segment taught, else estimating one,
    // and from the last segment's FSAL stage where the drive is the same there.
    let cfg = SolveConfig { t_end: 0.35, ..SolveConfig::default() };
    let burst = Burst { rounds: 3, ..Burst::default() };
    let model = Spatial::new(&SpatialParams { psi0: 0.01, ..Default::default() }, cfg.gravity).unwrap();
    let mut y = model.initial_state();
    let mut solver = Dopri5::new(cfg.opts);
    let mut walk = SegmentWalk::new(None);
    let (mut carry, mut last) = (None, None);
    while let Some(seg) = walk.next(&burst, cfg.t_end) {
        let piece = seg.coeffs(&burst.device);
        carry =
            carry.filter(|c: &Fsal<6>| last.is_some_and(|old| fsal_carries(&old, c.t, || piece.gas(seg.t0), false)));
        last = Some(piece);
        let (st, _) = solver.integrate_segment_carried(
            |t, y| model.rhs(piece.gas(t).into(), y),
            seg.t0,
            seg.t1,
            &mut y,
            &mut carry,
            walk.start_step(&seg, solver.proposed_step()),
            None,
        );
        assert_eq!(st, Status::Success);
        let (h, rejected) = solver.first_step();
        walk.learn(&seg, h, rejected);
    }
    let (s, _) = solve_spatial::<1>(vec![model], &burst, &cfg);
    assert_eq!(s[0].y_end.map(f64::to_bits), std::array::from_fn::<u64, 6, _>(|i| y[i].to_bits()));
    assert_eq!(s[0].stats, solver.stats());
}

#[test]
fn lanes_equal_the_scalar_integrator_bit_for_bit() {
    let cfg = SolveConfig::default();
    let burst = Burst::default();
    let models: Vec<Spatial> = (0..7)
        .map(|i| {
            let f = 0.6 + 0.1 * i as f64;
            Spatial::new(&SpatialParams { e: 0.05 * f, k3: 80.0 / f, ..Default::default() }, cfg.gravity).unwrap()
        })
        .collect();
    let one = solve_spatial::<1>(models.clone(), &burst, &cfg);
    for bits in [solve_spatial::<4>(models.clone(), &burst, &cfg), solve_spatial::<8>(models, &burst, &cfg)] {
        assert_eq!(bits.0, one.0);
        assert_eq!(
            bits.1.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
            one.1.iter().map(|v| v.to_bits()).collect::<Vec<_>>()
        );
    }
    let _ = SVector::<f64, 1>::zeros();
}

#[test]
fn spatial_batches_match_single_solves_for_every_thread_count() {
    use shoulderfire::solve::batch::{run_batch_with_threads, BatchInput, BatchOutput};
    use shoulderfire::solve::simulate::solve_into;
    let n = 37;
    let rows: Vec<SpatialParams> = (0..n)
        .map(|i| {
            let f = 0.6 + 0.8 * i as f64 / n as f64;
            let d = SpatialParams::default();
            SpatialParams { planar: Params { k1: 2000.0 * f, ..Params::default() }, e: d.e * (2.0 - f), ..d }
        })
        .collect();
    let flat: Vec<f64> = rows.iter().flat_map(|p| p.to_row()).collect();
    let burst = Burst::default();
    let cfg = SolveConfig::default();
    let input = BatchInput { params: &flat, burst: &burst, burst_rows: None, cfg, t_eval: None };
    let mut reference = Vec::new();
    for p in &rows {
        let m = Spatial::new(p, cfg.gravity).unwrap();
        let mut shots = vec![0.0; burst.rounds * 4];
        let s = solve_into(&m, &burst, &cfg, &mut shots, None, |_, _| {});
        reference.push((s, shots));
    }
    for threads in [1, 3] {
        let mut sums = vec![Summary::default(); n];
        let mut shots = vec![0.0; n * burst.rounds * 4];
        let mut out = BatchOutput { summaries: &mut sums, shot_angles: &mut shots, samples: None };
        run_batch_with_threads::<Spatial, N_SPATIAL>(&input, &mut out, Some(threads)).unwrap();
        for (i, (s, sh)) in reference.iter().enumerate() {
            assert_eq!(sums[i], *s, "row {i}, {threads} threads");
            assert_eq!(&shots[i * 12..(i + 1) * 12], &sh[..], "row {i}");
            assert!(s.psi_end.is_finite() && s.psi_end != 0.0);
        }
    }
    // A bad yaw field is reported with its row.
    let mut bad = flat.clone();
    let (w, it) = (shoulderfire::models::spatial::N_SPATIAL_PARAMS, shoulderfire::models::params::N_PARAMS + 1);
    bad[10 * w + it] = -1.0; // row 10: IT is the second yaw field
    let input = BatchInput { params: &bad, burst: &burst, burst_rows: None, cfg, t_eval: None };
    let err = input.validate::<Spatial, N_SPATIAL>().unwrap_err().to_string();
    assert!(err.starts_with("row 10:") && err.contains("IT"), "{err}");
}

/// The generalized forces f of Lagrange's equations (gas, device ports, aim torques,
/// springs, dampers, gravity with its preload, centrifugal and Coriolis terms; the
/// Lagrange test above checks them against the kinematics) and the whole 3x3 system
/// M(q) q'' = f solved by nalgebra's LU: the reference for the kernel's closed-form solve
/// and for any rewriting of it (issue 38 tried a block elimination).
fn full_system_accel(p: &SpatialParams, gravity: Gravity, drive: Drive, y: &SpatialState) -> Q {
    let model = Spatial::new(p, gravity).unwrap();
    let pl = &p.planar;
    let (x, th, ps, xd, thd, psd) = (y[0], y[1], y[2], y[3], y[4], y[5]);
    let (ma, mb, e, delta, l0, d0) = (pl.ma, pl.mb, p.e, pl.delta, pl.l0, pl.delta0);
    let iab = pl.ia + pl.ib;
    let g = model.gravity_accel();
    let (s0, c0) = pl.theta0.sin_cos();
    let (px, ptheta) = if gravity == Gravity::Compensated {
        (ma * g * s0, g * (mb * (l0 * c0 - d0 * s0) + ma * (pl.x0 * c0 - delta * s0)))
    } else {
        (0.0, 0.0)
    };
    let (s, co) = th.sin_cos();
    let (rh_a, rz_a) = (x * co - delta * s, x * s + delta * co);
    let (rh_b, rz_b) = (l0 * co - d0 * s, l0 * s + d0 * co);
    let cross = iab * s * co + ma * rh_a * rz_a + mb * rh_b * rz_b;
    let h0 = ma * (thd * thd * x + psd * psd * co * rh_a);
    let h1 = -2.0 * ma * x * xd * thd - psd * psd * cross;
    let h2 = 2.0 * ma * e * s * xd * thd + e * thd * thd * (ma * rh_a + mb * rh_b) + 2.0 * psd * thd * cross
        - 2.0 * ma * psd * xd * co * rh_a;
    let Drive { gas, aim } = drive;
    let um = x + pl.lm;
    let f = Q::new(
        -gas.axial - pl.c1 * xd - pl.k1 * (x - pl.x0) - ma * g * s + px + h0,
        gas.axial * pl.delta_p - pl.c2 * thd - pl.k2 * (th - pl.theta0) - g * (mb * rh_b + ma * rh_a) + ptheta + h1
            - gas.normal_v * um
            + aim.pitch,
        -gas.axial * e * co - p.c3 * psd - p.k3 * (ps - p.psi0)
            + h2
            + gas.normal_v * e * s
            + gas.normal_h * (um * co - pl.delta_p * s)
            + aim.yaw,
    );
    model.mass_matrix(y).lu().solve(&f).unwrap()
}

#[test]
fn the_closed_form_solve_is_the_full_mass_matrix_lu_solve_to_rounding() {
    // Every term at once and at scale: gas with device ports, aim torques, gravity raw
    // and compensated, fast motion (velocity terms), poses far from rest, either offset.
    for (k, gravity) in [Gravity::Compensated, Gravity::Raw, Gravity::Off].into_iter().enumerate() {
        for (i, e) in [0.05, -0.08, 0.0, 0.3].into_iter().enumerate() {
            let planar = Params { theta0: 0.1 * i as f64 - 0.1, lm: 0.4, ..Params::default() };
            let p =
                SpatialParams { e, psi0: 0.03 * k as f64, k3: 60.0 + 10.0 * i as f64, planar, ..Default::default() };
            let model = Spatial::new(&p, gravity).unwrap();
            for (j, (y, force, aim)) in [
                (SpatialState::from([0.19, 0.13, 0.04, -4.0, 3.0, -5.0]), 0.0, (0.0, 0.0)),
                (SpatialState::from([0.22, -0.2, -0.1, 2.0, -6.0, 4.0]), 9000.0, (3.0, -2.0)),
                (SpatialState::from([0.205, 0.6, 0.3, -1.2, 2.5, 6.0]), 150.0, (-40.0, 7.5)),
                (SpatialState::from([0.1, 1.2, -0.7, 0.5, 0.4, -0.3]), 4000.0, (0.0, 12.0)),
            ]
            .into_iter()
            .enumerate()
            {
                let gas = Gas { axial: force, normal_v: 0.07 * force, normal_h: -0.03 * force };
                let drive = Drive { gas, aim: Aim { pitch: aim.0, yaw: aim.1 } };
                let want = full_system_accel(&p, gravity, drive, &y);
                let got = model.rhs(drive, &y);
                // Rounding: relative to the largest term of each equation's scale.
                let scale = want.abs().max() + 1.0;
                for d in 0..3 {
                    let err = (got[3 + d] - want[d]).abs() / scale;
                    assert!(err < 1e-13, "gravity {k}, e {e}, state {j}, q''[{d}]: {} vs {}", got[3 + d], want[d]);
                }
            }
        }
    }
}
