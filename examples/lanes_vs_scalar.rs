//! The lane engine against the plain scalar integrator of `rust/method/rk.rs` on the same rows,
//! one thread each, in one run, for each pair (issue 15's first target is the ratio):
//!   cargo run --release --example lanes_vs_scalar [rows=20000] [rtol=1e-6]
use std::time::Instant;

use shoulderfire::method::rk::{Method, Options};
use shoulderfire::models::params::N_PARAMS;
use shoulderfire::solve::batch::{run_batch_with_threads, BatchInput, BatchOutput};
use shoulderfire::solve::simulate::solve_scalar;
use shoulderfire::{Burst, Gravity, Params, Planar, SolveConfig, Status, Summary};

#[path = "common/rows.rs"]
mod rows;

/// Trajectories per second of the scalar integrator, segment by segment, and the sum of
/// theta_end (to check both solve the same problems).
fn scalar(params: &[f64], burst: &Burst, cfg: &SolveConfig) -> (f64, f64) {
    let t = Instant::now();
    let mut sum = 0.0;
    for row in params.chunks(N_PARAMS) {
        let model = Planar::new(&Params::from_slice(row).unwrap(), Gravity::Compensated).unwrap();
        let (st, y, _) = solve_scalar(&model, burst, cfg);
        assert_eq!(st, Status::Success);
        sum += y[1];
    }
    (params.len() as f64 / N_PARAMS as f64 / t.elapsed().as_secs_f64(), sum)
}

fn lanes(params: &[f64], burst: &Burst, cfg: &SolveConfig) -> (f64, f64) {
    let n = params.len() / N_PARAMS;
    let input = BatchInput { params, burst, burst_rows: None, cfg: *cfg, t_eval: None };
    let mut sums = vec![Summary::default(); n];
    let mut shots = vec![0.0; n * burst.rounds * 2];
    let t = Instant::now();
    let mut out = BatchOutput { summaries: &mut sums, shot_angles: &mut shots, samples: None };
    run_batch_with_threads::<Planar, 4>(&input, &mut out, Some(1)).unwrap();
    (n as f64 / t.elapsed().as_secs_f64(), sums.iter().map(|s| s.y_end[1]).sum())
}

fn main() {
    let arg = |i: usize| std::env::args().nth(i);
    let n: usize = arg(1).map_or(20_000, |a| a.parse().expect("rows"));
    let rtol: f64 = arg(2).map_or(1e-6, |a| a.parse().expect("rtol"));
    let (params, burst) = (rows::random_params(n), Burst::default());
    for method in [Method::Dopri5, Method::Dop853] {
        let opts = Options { rtol, atol: rtol * 1e-3, method, ..Options::default() };
        let cfg = SolveConfig { opts, ..SolveConfig::default() };
        let (mut s, mut l) = (Vec::new(), Vec::new());
        for _ in 0..5 {
            let (rs, sum_s) = scalar(&params, &burst, &cfg);
            let (rl, sum_l) = lanes(&params, &burst, &cfg);
            assert_eq!(sum_s.to_bits(), sum_l.to_bits(), "the same bits");
            s.push(rs);
            l.push(rl);
        }
        let (ms, ml) = (rows::median(s), rows::median(l));
        println!(
            "{method:?}, rtol {rtol:e}, 1 thread, {n} rows: scalar {ms:.0} traj/s, lane engine {ml:.0} traj/s, ratio {:.2}",
            ml / ms
        );
    }
}
