//! The engine against an independent yardstick: a plain scalar DOPRI5 written here from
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

use nalgebra::Vector4;
use rayon::prelude::*;
use shoulderfire::batch::{run_batch_with_threads, BatchInput, BatchOutput};
use shoulderfire::dynamics::Dynamics;
use shoulderfire::params::N_PARAMS;
use shoulderfire::rk::Options;
use shoulderfire::simulate::solve_scalar;
use shoulderfire::{Burst, Gravity, Params, Planar, SolveConfig, Status, Summary};

#[path = "common/rows.rs"]
mod rows;

// Dormand & Prince (1980), as printed by Hairer (dopri5.f).
const C: [f64; 7] = [0.0, 0.2, 0.3, 0.8, 8.0 / 9.0, 1.0, 1.0];
const A: [[f64; 6]; 7] = [
    [0.0; 6],
    [0.2, 0.0, 0.0, 0.0, 0.0, 0.0],
    [3.0 / 40.0, 9.0 / 40.0, 0.0, 0.0, 0.0, 0.0],
    [44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0, 0.0, 0.0, 0.0],
    [19372.0 / 6561.0, -25360.0 / 2187.0, 64448.0 / 6561.0, -212.0 / 729.0, 0.0, 0.0],
    [9017.0 / 3168.0, -355.0 / 33.0, 46732.0 / 5247.0, 49.0 / 176.0, -5103.0 / 18656.0, 0.0],
    [35.0 / 384.0, 0.0, 500.0 / 1113.0, 125.0 / 192.0, -2187.0 / 6784.0, 11.0 / 84.0],
];
const E: [f64; 7] =
    [71.0 / 57600.0, 0.0, -71.0 / 16695.0, 71.0 / 1920.0, -17253.0 / 339200.0, 22.0 / 525.0, -1.0 / 40.0];

/// One trajectory by the yardstick; returns theta(t_end).
fn yardstick(model: &Planar, burst: &Burst, t_end: f64, rtol: f64, atol: f64) -> f64 {
    let mut y: Vector4<f64> = Dynamics::<4>::initial_state(model);
    let mut facold: f64 = 1e-4;
    for seg in burst.segments(t_end) {
        let piece = seg.coeffs(&burst.device);
        let f = |t: f64, y: &Vector4<f64>| Dynamics::<4>::rhs(model, piece.gas(t).into(), y);
        let (mut t, t1) = (seg.t0, seg.t1);
        let sk = |y0: &Vector4<f64>, y1: &Vector4<f64>| y0.zip_map(y1, |a, b| atol + rtol * a.abs().max(b.abs()));
        let mut k0 = f(t, &y);
        // Hairer's hinit.
        let s0 = sk(&y, &y);
        let (dnf, dny) = (k0.component_div(&s0).norm_squared(), y.component_div(&s0).norm_squared());
        let mut h = if dnf <= 1e-10 || dny <= 1e-10 { 1e-6 } else { (dny / dnf).sqrt() * 0.01 };
        h = h.min(t1 - t);
        let f1 = f(t + h, &(y + k0 * h));
        let der2 = (f1 - k0).component_div(&s0).norm() / h;
        let der12 = der2.max(dnf.sqrt());
        let h1 = if der12 <= 1e-15 { (h * 1e-3).max(1e-6) } else { (0.01 / der12).powf(0.2) };
        h = (100.0 * h).min(h1).min(t1 - t);
        let mut rejected = false;
        loop {
            let last = t + 1.01 * h >= t1;
            if last {
                h = t1 - t;
            }
            let mut k = [k0; 7];
            for s in 1..7 {
                let mut ys = y;
                for j in 0..s {
                    ys += k[j] * (A[s][j] * h);
                }
                k[s] = f(t + C[s] * h, &ys);
            }
            let mut y1 = y;
            for j in 0..6 {
                y1 += k[j] * (A[6][j] * h);
            }
            let mut e = Vector4::zeros();
            for j in 0..7 {
                e += k[j] * (E[j] * h);
            }
            let err = (e.component_div(&sk(&y, &y1)).norm_squared() / 4.0).sqrt();
            // Hairer's PI controller: fac11 = err^0.2 - 0.04, fac = fac11 / facold^0.04 / 0.9.
            let fac11 = err.powf(0.2 - 0.04 * 0.75);
            if err <= 1.0 {
                let fac = (fac11 / facold.powf(0.04) / 0.9).clamp(0.1, 5.0);
                facold = err.max(1e-4);
                y = y1;
                k0 = k[6];
                t = if last { t1 } else { t + h };
                let h_new = h / fac;
                h = if rejected { h_new.min(h) } else { h_new };
                rejected = false;
                if last {
                    break;
                }
            } else {
                h /= (fac11 / 0.9).min(5.0);
                rejected = true;
            }
        }
    }
    y[1]
}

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
        let one = |m: &Planar| yardstick(m, &burst, cfg.t_end, rtol, opts.atol);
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
