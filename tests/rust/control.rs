//! The delayed aim control in the core: lanes against the scalar reference bit for bit
//! (both pairs, both models, saturation, a device, raw gravity, passive rows beside
//! controlled ones), the history's bound, and the unstable loop's status.
use shoulderfire::method::rk::Method;
use shoulderfire::models::control::Axis;
use shoulderfire::models::device::Device;
use shoulderfire::models::dynamics::Dynamics;
use shoulderfire::models::spatial::{Spatial, SpatialParams, N_SPATIAL};
use shoulderfire::solve::simulate::solve_scalar;
use shoulderfire::{Burst, Gravity, Options, Params, Planar, PulseShape, SolveConfig, Status, Summary};

#[path = "common/lanes.rs"]
mod common;

/// The summaries, their values as bits (NaN equal to itself) and the shot values' bits.
fn lanes<M: Dynamics<N>, const L: usize, const N: usize>(
    models: &[M],
    burst: &Burst,
    cfg: &SolveConfig,
) -> (Vec<Summary>, Vec<u64>, Vec<u64>) {
    let (sums, shots) = common::solve_lanes::<M, L, N>(models, burst, cfg);
    let bits = sums.iter().flat_map(|s| format!("{s:?}").into_bytes().into_iter().map(u64::from)).collect();
    (sums, bits, shots.iter().map(|v| v.to_bits()).collect())
}

fn pitch(kp: f64, kd: f64, tmax: f64) -> Axis {
    Axis { kp, kd, tmax }
}

/// Planar shooters: passive, PD, saturated PD, a short delay.
fn planar_shooters() -> Vec<Planar> {
    let base = Params { theta0: 0.03, ..Params::default() };
    [
        base,
        Params { tau_c: 0.15, pitch_control: pitch(60.0, 6.0, f64::INFINITY), ..base },
        Params { tau_c: 0.2, pitch_control: pitch(150.0, 10.0, 2.0), ..base },
        Params { tau_c: 0.05, k1: 1500.0, pitch_control: pitch(30.0, 3.0, 8.0), ..base },
        Params { c2: 20.0, ..base },
    ]
    .iter()
    .map(|p| Planar::new(p, Gravity::Raw).unwrap())
    .collect()
}

fn spatial_shooters() -> Vec<Spatial> {
    let base = SpatialParams::default();
    let ctl = Params { tau_c: 0.18, pitch_control: pitch(60.0, 6.0, 5.0), ..base.planar };
    [
        base,
        SpatialParams { planar: ctl, yaw_control: pitch(40.0, 4.0, f64::INFINITY), ..base },
        SpatialParams { planar: ctl, ..base },
        SpatialParams { yaw_control: pitch(80.0, 8.0, 1.5), ..base },
    ]
    .iter()
    .map(|p| Spatial::new(p, Gravity::Compensated).unwrap())
    .collect()
}

fn bursts() -> Vec<Burst> {
    let device = Device { eta: 0.3, kappa_v: 0.04, kappa_h: 0.02 };
    vec![
        Burst { rounds: 10, ..Burst::default() },
        Burst { rounds: 6, shape: PulseShape::BoreExp, device, ..Burst::default() },
    ]
}

/// Every lane count gives the scalar reference's bits, and the engine's steps.
fn check_against_scalar<M: Dynamics<N>, const N: usize>(models: &[M]) {
    for method in [Method::Dopri5, Method::Dop853] {
        for burst in bursts() {
            let cfg = SolveConfig { t_end: 1.2, opts: Options { method, ..Options::default() }, ..Default::default() };
            let one = lanes::<M, 1, N>(models, &burst, &cfg);
            let four = lanes::<M, 4, N>(models, &burst, &cfg);
            let eight = lanes::<M, 8, N>(models, &burst, &cfg);
            assert!(four.1 == one.1 && four.2 == one.2, "{method:?}: 4 lanes");
            assert!(eight.1 == one.1 && eight.2 == one.2, "{method:?}: 8 lanes");
            for (i, m) in models.iter().enumerate() {
                let (st, y, stats) = solve_scalar(m, &burst, &cfg);
                let s = one.0[i];
                assert_eq!(st, Status::Success, "{method:?} row {i}");
                assert_eq!(s.status, st);
                let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
                assert_eq!(bits(&s.y_end[..N]), bits(y.as_slice()), "{method:?} row {i}");
                let steps = |s: shoulderfire::Stats| (s.nsteps, s.naccepted, s.nrejected, s.nhistory);
                assert_eq!(steps(s.stats), steps(stats), "{method:?} row {i}");
                assert_eq!(m.control().is_active(), stats.nhistory > 0, "row {i}: history only under control");
            }
        }
    }
}

#[test]
fn controlled_lanes_are_the_scalar_integrator_bit_for_bit() {
    check_against_scalar::<Planar, 4>(&planar_shooters());
    check_against_scalar::<Spatial, N_SPATIAL>(&spatial_shooters());
}

#[test]
fn the_history_is_bounded_by_one_delay_not_by_t_end_or_rounds() {
    let p = Params { tau_c: 0.2, pitch_control: pitch(60.0, 6.0, f64::INFINITY), ..Params::default() };
    let m = Planar::new(&p, Gravity::Compensated).unwrap();
    let peak = |rounds: usize, t_end: f64| {
        let burst = Burst { rounds, ..Burst::default() };
        let cfg = SolveConfig { t_end, ..Default::default() };
        let (st, _, stats) = solve_scalar(&m, &burst, &cfg);
        assert_eq!(st, Status::Success);
        (stats.nhistory, stats.naccepted)
    };
    let (h10, n10) = peak(10, 1.2);
    let (h30, n30) = peak(30, 3.2);
    let (h30_long, n30_long) = peak(30, 10.0);
    // Three times the steps (and more), the same history: the steps inside one delay.
    assert!(n30 > 2 * n10 && n30_long > n30, "{n10} {n30} {n30_long}");
    assert!(h30 <= h10 + h10 / 4 && h30_long == h30, "history {h10}, {h30}, {h30_long}");
    assert!(h10 < n10 / 2, "history {h10} of {n10} steps");
}

#[test]
fn gains_too_high_for_the_delay_are_reported_as_an_unstable_loop() {
    // Kp far above what a delay of 0.2 s allows: the loop's oscillation grows.
    let p = Params { tau_c: 0.2, pitch_control: pitch(2000.0, 0.0, f64::INFINITY), ..Params::default() };
    let m = Planar::new(&p, Gravity::Compensated).unwrap();
    let cfg = SolveConfig { t_end: 5.0, ..Default::default() };
    let burst = Burst::default();
    let (st, _, _) = solve_scalar(&m, &burst, &cfg);
    assert_eq!(st, Status::ClosedLoopUnstable);
    let (sums, _, _) = lanes::<Planar, 4, 4>(&[m, m], &burst, &cfg);
    assert_eq!(sums[0].status, Status::ClosedLoopUnstable);
    assert!(sums[0].t_reached > 0.2 && sums[0].t_reached < 5.0, "{}", sums[0].t_reached);
    // Saturated, the same gains stay bounded: no status.
    let sat = Params { pitch_control: pitch(2000.0, 0.0, 3.0), ..p };
    let (st, y, _) = solve_scalar(&Planar::new(&sat, Gravity::Compensated).unwrap(), &burst, &cfg);
    assert_eq!(st, Status::Success);
    assert!(y[1].abs() < 0.5);
}

#[test]
fn bad_control_fields_are_rejected_by_name() {
    let bad = [
        (Params { tau_c: 0.0, ..Params::default() }, "tau_c"),
        (Params { tau_c: f64::NAN, ..Params::default() }, "tau_c"),
        (Params { pitch_control: pitch(-1.0, 0.0, 1.0), ..Params::default() }, "Kp_theta"),
        (Params { pitch_control: pitch(1.0, f64::INFINITY, 1.0), ..Params::default() }, "Kd_theta"),
        (Params { pitch_control: pitch(1.0, 1.0, 0.0), ..Params::default() }, "Tmax_theta"),
    ];
    for (p, name) in bad {
        let err = p.validate().unwrap_err().to_string();
        assert!(err.contains(name), "{err}");
    }
    let s = SpatialParams { yaw_control: pitch(1.0, -2.0, 1.0), ..SpatialParams::default() };
    assert!(s.validate().unwrap_err().to_string().contains("Kd_psi"));
}
