//! A fixed workload for profilers (perf, callgrind): N default trajectories with
//! K1, K2, C1, C2 uniform in +-50 %, on the current rayon pool. Further arguments:
//! `device` fires them through a muzzle device (eta 0.3, kappa_v 0.04, kappa_h 0.03),
//! `spatial` solves the spatial model (yaw fields at their defaults).
//!   cargo build --profile profiling --example profile_batch
//!   valgrind --tool=callgrind target/profiling/examples/profile_batch 2000
use shoulderfire::batch::{run_batch, BatchInput, BatchOutput};
use shoulderfire::{Burst, SolveConfig, Summary};

#[path = "common/rows.rs"]
mod rows;

fn main() {
    let n: usize = std::env::args().nth(1).map_or(20_000, |a| a.parse().expect("N"));
    let params = rows::random_params(n);
    let flags: Vec<String> = std::env::args().skip(2).collect();
    let device = flags.iter().any(|a| a == "device");
    let spatial = flags.iter().any(|a| a == "spatial");
    let burst = Burst {
        device: if device {
            shoulderfire::excitation::Device { eta: 0.3, kappa_v: 0.04, kappa_h: 0.03 }
        } else {
            Default::default()
        },
        ..Burst::default()
    };
    let yaw = shoulderfire::spatial::SpatialParams::default();
    let rows: Vec<f64> = if spatial {
        params
            .chunks(shoulderfire::params::N_PARAMS)
            .flat_map(|r| {
                let planar = shoulderfire::Params::from_slice(r).expect("a valid row");
                shoulderfire::spatial::SpatialParams { planar, ..yaw }.to_row()
            })
            .collect()
    } else {
        params
    };
    let input =
        BatchInput { params: &rows, burst: &burst, burst_rows: None, cfg: SolveConfig::default(), t_eval: None };
    let mut summaries = vec![Summary::default(); n];
    let mut shots = vec![0.0; n * burst.rounds * shoulderfire::shots::shot_values(if spatial { 3 } else { 2 })];
    let t = std::time::Instant::now();
    let mut out = BatchOutput { summaries: &mut summaries, shot_angles: &mut shots, samples: None };
    if spatial {
        run_batch::<shoulderfire::spatial::Spatial, 6>(&input, &mut out).unwrap();
    } else {
        run_batch::<shoulderfire::Planar, 4>(&input, &mut out).unwrap();
    }
    let dt = t.elapsed().as_secs_f64();
    let mean: f64 = summaries.iter().map(|s| s.theta_end).sum::<f64>() / n as f64;
    println!("{n} trajectories in {dt:.3} s: {:.0}/s; mean theta_end {mean:.9e}", n as f64 / dt);
}
