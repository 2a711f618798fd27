//! What one Phi costs in the hit kernel's vector loop against libm's erfc, per value:
//!   cargo run --release --example phi_cost
use std::hint::black_box;
use std::time::Instant;

use shoulderfire::impact::normal::phi_of_offsets;

fn main() {
    for n in [13usize, 16, 64, 1000] {
        let centres: Vec<f64> = (0..n).map(|i| -3.0 + 6.0 * i as f64 / n as f64).collect();
        let mut out = vec![0.0; n];
        let reps = 4_000_000 / n;
        let t = Instant::now();
        for r in 0..reps {
            phi_of_offsets(black_box(0.1 + 1e-9 * r as f64), &centres, 0.7, &mut out);
            black_box(&out);
        }
        let vec_ns = t.elapsed().as_secs_f64() / (reps * n) as f64 * 1e9;
        let t = Instant::now();
        for r in 0..reps {
            let e = black_box(0.1 + 1e-9 * r as f64);
            for (o, c) in out.iter_mut().zip(&centres) {
                *o = 0.5 * libm::erfc(-std::f64::consts::FRAC_1_SQRT_2 * ((e - c) / 0.7));
            }
            black_box(&out);
        }
        let libm_ns = t.elapsed().as_secs_f64() / (reps * n) as f64 * 1e9;
        println!("n {n}: vector phi {vec_ns:.2} ns per value, libm {libm_ns:.2} ns ({:.1}x)", libm_ns / vec_ns);
    }
}
