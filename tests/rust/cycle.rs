//! The operating group's cycle (solve/cycle.rs): its conservation laws, and its
//! published anchor numbers from MODEL.md.

use nalgebra::SVector;
use shoulderfire::models::carrier::{extra_energy, free_accel, Carrier, FireMode};
use shoulderfire::models::device::Gas;
use shoulderfire::models::dynamics::{Drive, Dynamics};
use shoulderfire::models::planar::{Planar, N_PLANAR};
use shoulderfire::solve::cycle::{solve_cycle, CycleInput, CycleOut, Firing, Outcome};
use shoulderfire::{Burst, Gravity, Options, Params, SolveConfig};

fn automatic(
    rounds: usize,
    carrier: Carrier,
    t_end: f64,
) -> (shoulderfire::Summary, shoulderfire::solve::cycle::CycleReport) {
    let model = Planar::new(&Params::default(), Gravity::Compensated).unwrap();
    let burst = Burst { rounds, ..Burst::default() };
    let firing = Firing { mode: FireMode::Automatic, pulls: vec![] };
    let cfg = SolveConfig {
        t_end,
        opts: Options { rtol: 1e-10, atol: 1e-13, ..Options::default() },
        ..SolveConfig::default()
    };
    let mut shots = vec![0.0; rounds * 2];
    let input = CycleInput { model: &model, carrier: &carrier, burst: &burst, firing: &firing, cfg: &cfg };
    solve_cycle::<Planar, N_PLANAR, 6>(&input, CycleOut { shot_angles: &mut shots, t_eval: &[], samples: None })
}

#[test]
fn the_default_mechanism_fires_at_its_published_rate() {
    let (summary, report) = automatic(5, Carrier::default(), 1.0);
    println!("{summary:?}\n{report:?}\nrate {}", report.cyclic_rate());
    assert_eq!(report.outcome, Outcome::Complete);
    let expect = [0.0, 68.98e-3, 139.22e-3, 209.59e-3, 280.02e-3];
    for (a, b) in report.shot_times.iter().zip(expect) {
        assert!((a - b).abs() < 0.01e-3, "{:?}", report.shot_times);
    }
}
