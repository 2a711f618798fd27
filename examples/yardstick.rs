//! The engine against an independent yardstick (`common/yardstick.rs`): a plain scalar DOPRI5 from
//! Hairer, Norsett & Wanner's coefficients, with none of this crate's integrator code
//! (its own stages, error norm, PI step control with libm powf, Hairer's initial step),
//! on the same physics (the crate's planar right-hand side and the burst's force, which
//! it restarts at every pulse edge). All in one run, on the same rows:
//!   - the lane engine on 1 thread and on every core,
//!   - the crate's scalar integrator (`solve_scalar`) on 1 thread,
//!   - the yardstick on 1 thread and on every core (rayon over rows).
//!
//!   cargo run --release --example yardstick [rows=20000] [rtol=1e-6] [rounds=5]
use std::time::Instant;

use rayon::prelude::*;
use shoulderfire::method::rk::Options;
use shoulderfire::models::params::N_PARAMS;
use shoulderfire::solve::batch::{run_batch_with_threads, BatchInput, BatchOutput};
use shoulderfire::solve::simulate::solve_scalar;
use shoulderfire::{Burst, Gravity, Params, Planar, SolveConfig, Status, Summary};

#[path = "common/yardstick.rs"]
mod plain;
#[path = "common/rows.rs"]
mod rows;

fn main() {
    let arg = |i: usize| std::env::args().nth(i);
    let n: usize = arg(1).map_or(20_000, |a| a.parse().expect("rows"));
    let rtol: f64 = arg(2).map_or(1e-6, |a| a.parse().expect("rtol"));
    let rounds: usize = arg(3).map_or(5, |a| a.parse().expect("rounds"));
    let params = rows::random_params(n);
    let burst = Burst::default();
    let opts = Options { rtol, atol: rtol * 1e-3, ..Options::default() };
    let cfg = SolveConfig { opts, ..SolveConfig::default() };
    let models: Vec<Planar> = params
        .chunks(N_PARAMS)
        .map(|r| Planar::new(&Params::from_slice(r).unwrap(), Gravity::Compensated).unwrap())
        .collect();
    let threads = rayon::current_num_threads();
    let lanes = |t: Option<usize>| {
        let input = BatchInput { params: &params, burst: &burst, burst_rows: None, cfg, t_eval: None };
        let mut sums = vec![Summary::default(); n];
        let mut shots = vec![0.0; n * burst.rounds * 2];
        let start = Instant::now();
        let mut out = BatchOutput { summaries: &mut sums, shot_angles: &mut shots, samples: None };
        run_batch_with_threads::<Planar, 4>(&input, &mut out, t).unwrap();
        (n as f64 / start.elapsed().as_secs_f64(), sums.iter().map(|s| s.y_end[1]).sum::<f64>())
    };
    let scalar = || {
        let start = Instant::now();
        let mut sum = 0.0;
        for m in &models {
            let (st, y, _) = solve_scalar(m, &burst, &cfg);
            assert_eq!(st, Status::Success);
            sum += y[1];
        }
        (n as f64 / start.elapsed().as_secs_f64(), sum)
    };
    let plain = |par: bool| {
        let start = Instant::now();
        let one = |m: &Planar| plain::yardstick(m, &burst, cfg.t_end, rtol, opts.atol);
        let sum: f64 = if par { models.par_iter().map(one).sum() } else { models.iter().map(one).sum() };
        (n as f64 / start.elapsed().as_secs_f64(), sum)
    };
    let mut r: [Vec<f64>; 5] = Default::default();
    for _ in 0..rounds {
        let (l1, sl) = lanes(Some(1));
        let (ln, _) = lanes(None);
        let (s1, ss) = scalar();
        let (p1, sp) = plain(false);
        let (pn, _) = plain(true);
        assert_eq!(sl.to_bits(), ss.to_bits(), "the lane engine and the scalar integrator agree bit for bit");
        assert!((sp - sl).abs() / (n as f64) < 100.0 * rtol, "the yardstick solves the same problems");
        for (v, x) in r.iter_mut().zip([l1, ln, s1, p1, pn]) {
            v.push(x);
        }
    }
    let [l1, ln, s1, p1, pn] = r.map(rows::median);
    println!("DOPRI5, rtol {rtol:e}, {n} rows, medians of {rounds} interleaved rounds (traj/s):");
    println!("  lane engine      1 thread {l1:9.0}   {threads} threads {ln:9.0}");
    println!("  scalar (crate)   1 thread {s1:9.0}");
    println!("  plain yardstick  1 thread {p1:9.0}   {threads} threads {pn:9.0}");
    println!(
        "  lane engine / scalar (1 thread) {:.2}; / yardstick: 1 thread {:.2}, {threads} threads {:.2}",
        l1 / s1,
        l1 / p1,
        ln / pn
    );
}
