//! Batch throughput of the spatial model against the planar one: the same rows (K1
//! and C2 varied, the yaw fields at their defaults), the same batch path
//! (`run_batch_with_threads`, every core), medians of interleaved rounds:
//!   cargo run --release --example spatial_throughput 200000
use std::time::Instant;

use shoulderfire::models::spatial::{Spatial, SpatialParams, N_SPATIAL};
use shoulderfire::solve::batch::{run_batch_with_threads, BatchInput, BatchOutput, RowModel};
use shoulderfire::{Burst, Params, Planar, SolveConfig, Summary};

fn planar(i: usize, n: usize) -> Params {
    let f = 0.5 + i as f64 / n as f64;
    Params { k1: 2000.0 * f, c2: 64.7 * (2.0 - f), ..Params::default() }
}

/// Trajectories per second of one batch of model `M` over the row-major `params`.
fn rate<M: RowModel<N>, const N: usize>(params: &[f64], n: usize, burst: &Burst) -> f64 {
    let input = BatchInput { params, burst, burst_rows: None, cfg: SolveConfig::default(), t_eval: None };
    let mut sums = vec![Summary::default(); n];
    let mut shots = vec![0.0; n * burst.rounds * shoulderfire::observe::shots::shot_values(M::DOF)];
    let t = Instant::now();
    let mut out = BatchOutput { summaries: &mut sums, shot_angles: &mut shots, samples: None };
    run_batch_with_threads::<M, N>(&input, &mut out, None).expect("valid batch");
    n as f64 / t.elapsed().as_secs_f64()
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn main() {
    let n: usize = std::env::args().nth(1).map_or(200_000, |a| a.parse().expect("rows"));
    let burst = Burst::default();
    let yaw = SpatialParams::default();
    let planar_rows: Vec<f64> = (0..n).flat_map(|i| planar(i, n).to_array()).collect();
    let spatial_rows: Vec<f64> = (0..n).flat_map(|i| SpatialParams { planar: planar(i, n), ..yaw }.to_row()).collect();
    let (mut p, mut s) = (Vec::new(), Vec::new());
    for round in 0..5 {
        p.push(rate::<Planar, 4>(&planar_rows, n, &burst));
        s.push(rate::<Spatial, N_SPATIAL>(&spatial_rows, n, &burst));
        println!("round {round}: planar {:.0} traj/s, spatial {:.0} traj/s", p[round], s[round]);
    }
    let (mp, ms) = (median(p), median(s));
    println!("median: planar {mp:.0} traj/s, spatial {ms:.0} traj/s, ratio {:.2}", ms / mp);
}
