//! A fixed workload for profilers (perf, callgrind): N default trajectories with
//! K1, K2, C1, C2 uniform in +-50 %, on the current rayon pool. Further arguments:
//! `device` fires them through a muzzle device (eta 0.3, kappa_v 0.04, kappa_h 0.03),
//! `spatial` solves the spatial model (yaw fields at their defaults), `control` gives every
//! shooter the delayed aim control of the `trained` preset (docs/control.md: tau_c 0.15 s,
//! Kp 259.7 N m/rad on pitch and 381.0 on yaw, |T| <= 20 N m), `long` fires 10 rounds
//! over 1 s instead of 3 over 0.3 s.
//!   cargo build --profile profiling --example profile_batch
//!   valgrind --tool=callgrind target/profiling/examples/profile_batch 2000
use shoulderfire::solve::batch::{run_batch, BatchInput, BatchOutput};
use shoulderfire::{Burst, SolveConfig, Summary};

#[path = "common/rows.rs"]
mod rows;

fn main() {
    let n: usize = std::env::args().nth(1).map_or(20_000, |a| a.parse().expect("N"));
    let params = rows::random_params(n);
    let flags: Vec<String> = std::env::args().skip(2).collect();
    let device = flags.iter().any(|a| a == "device");
    let spatial = flags.iter().any(|a| a == "spatial");
    let control = flags.iter().any(|a| a == "control");
    let long = flags.iter().any(|a| a == "long");
    let scalar = flags.iter().any(|a| a == "scalar");
    let burst = Burst {
        device: if device {
            shoulderfire::models::device::Device { eta: 0.3, kappa_v: 0.04, kappa_h: 0.03 }
        } else {
            Default::default()
        },
        rounds: if long { 10 } else { 3 },
        ..Burst::default()
    };
    let trained = |kp: f64| shoulderfire::models::control::Axis { kp, kd: 0.0, tmax: 20.0 };
    let yaw = shoulderfire::models::spatial::SpatialParams::default();
    let mut params = params;
    if control {
        for r in params.chunks_mut(shoulderfire::models::params::N_PARAMS) {
            let mut p = shoulderfire::Params::from_slice(r).expect("a valid row");
            p.tau_c = 0.15;
            p.pitch_control = trained(259.7);
            r.copy_from_slice(&p.to_array());
        }
    }
    let rows: Vec<f64> = if spatial {
        params
            .chunks(shoulderfire::models::params::N_PARAMS)
            .flat_map(|r| {
                let planar = shoulderfire::Params::from_slice(r).expect("a valid row");
                let yaw_control = if control { trained(381.0) } else { yaw.yaw_control };
                shoulderfire::models::spatial::SpatialParams { planar, yaw_control, ..yaw }.to_row()
            })
            .collect()
    } else {
        params
    };
    let cfg = SolveConfig { t_end: if long { 1.0 } else { 0.3 }, ..SolveConfig::default() };
    let input = BatchInput { params: &rows, burst: &burst, burst_rows: None, cfg, t_eval: None };
    let mut summaries = vec![Summary::default(); n];
    let mut shots =
        vec![0.0; n * burst.rounds * shoulderfire::observe::shots::shot_values(if spatial { 3 } else { 2 })];
    let t = std::time::Instant::now();
    let mut out = BatchOutput { summaries: &mut summaries, shot_angles: &mut shots, samples: None };
    if scalar {
        for (row, s) in rows.chunks(shoulderfire::models::params::N_PARAMS).zip(out.summaries.iter_mut()) {
            let p = shoulderfire::Params::from_slice(row).expect("a valid row");
            let model = shoulderfire::Planar::new(&p, cfg.gravity).expect("a valid model");
            let (status, y, stats) = shoulderfire::solve::simulate::solve_scalar(&model, &burst, &cfg);
            assert_eq!(status, shoulderfire::Status::Success);
            s.theta_end = y[1] - p.theta0;
            s.stats = stats;
        }
    } else if spatial {
        run_batch::<shoulderfire::models::spatial::Spatial, 6>(&input, &mut out).unwrap();
    } else {
        run_batch::<shoulderfire::Planar, 4>(&input, &mut out).unwrap();
    }
    let dt = t.elapsed().as_secs_f64();
    let sum: f64 = summaries.iter().map(|s| s.theta_end).sum::<f64>();
    let mean = sum / n as f64;
    let steps: f64 = summaries.iter().map(|s| s.stats.nsteps as f64).sum::<f64>() / n as f64;
    let nfev: f64 = summaries.iter().map(|s| s.stats.nfev as f64).sum::<f64>() / n as f64;
    println!(
        "{n} trajectories in {dt:.3} s: {:.0}/s; mean theta_end {mean:.9e} (sum bits {:016x}); {steps:.1} steps, \
         {nfev:.1} evaluations",
        n as f64 / dt,
        sum.to_bits()
    );
}
