//! What one right-hand side of the planar model costs, for one trajectory and for a
//! lane group, each as a dependent chain (as the stages of a step are): the ceiling
//! of the lane engine's speed-up over the scalar integrator.
//!   cargo run --release --example kernel_cost
//! (`L8=1` measures 8 lanes with AVX2 instead: two registers per value.)
use std::hint::black_box;
use std::time::Instant;

use shoulderfire::method::simd::F;
use shoulderfire::models::device::Gas;
use shoulderfire::models::dynamics::Dynamics;
use shoulderfire::{Gravity, Planar, PlanarState};

type Lanes<const L: usize> = <Planar as Dynamics<4>>::Lanes<L>;

/// n dependent evaluations of L lanes; returns a value so nothing is optimized away.
#[inline(always)]
fn lanes<const L: usize>(c: &Lanes<L>, n: usize) -> f64 {
    let mut y = [[0.19; L], [0.01; L], [-0.8; L], [0.2; L]];
    for _ in 0..n {
        let k = <Planar as Dynamics<4>>::rhs_lanes::<L>(black_box(c), Gas::axial(F([1000.0; L])).into(), &y);
        for i in 0..4 {
            for l in 0..L {
                y[i][l] += 1e-9 * k[i][l];
            }
        }
    }
    y[1][L - 1]
}

#[inline(always)]
fn scalar(m: &Planar, n: usize) -> f64 {
    let mut y = PlanarState::new(0.19, 0.01, -0.8, 0.2);
    for _ in 0..n {
        y += Dynamics::<4>::rhs(black_box(m), Gas::axial(1000.0).into(), &y) * 1e-9;
    }
    y[1]
}

/// (scalar ns per evaluation, lane-group ns per evaluation, lanes) with the widest
/// vectors the CPU has, as the engine picks them.
fn measure(m: &Planar, n: usize) -> (f64, f64, usize) {
    #[inline(always)]
    fn run<const L: usize>(m: &Planar, n: usize) -> (f64, f64, usize) {
        let mut c = <Planar as Dynamics<4>>::zero_lanes::<L>();
        for l in 0..L {
            m.set_lane(&mut c, l);
        }
        let t = Instant::now();
        black_box(scalar(m, n));
        let ts = t.elapsed().as_secs_f64() / n as f64;
        let t = Instant::now();
        black_box(lanes::<L>(&c, n / 4));
        (ts * 1e9, t.elapsed().as_secs_f64() / (n / 4) as f64 * 1e9, L)
    }
    #[cfg(target_arch = "x86_64")]
    {
        #[target_feature(enable = "avx512f")]
        unsafe fn avx512(m: &Planar, n: usize) -> (f64, f64, usize) {
            run::<8>(m, n)
        }
        #[target_feature(enable = "avx2")]
        unsafe fn avx2(m: &Planar, n: usize) -> (f64, f64, usize) {
            run::<4>(m, n)
        }
        if std::arch::is_x86_feature_detected!("avx512f") {
            // SAFETY: the CPU supports AVX-512F, checked just above.
            return unsafe { avx512(m, n) };
        }
        #[target_feature(enable = "avx2")]
        unsafe fn avx2_8(m: &Planar, n: usize) -> (f64, f64, usize) {
            run::<8>(m, n)
        }
        if std::env::var_os("L8").is_some() && std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU supports AVX2, checked just above.
            return unsafe { avx2_8(m, n) };
        }
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU supports AVX2, checked just above.
            return unsafe { avx2(m, n) };
        }
    }
    run::<4>(m, n)
}

fn main() {
    let m = Planar::new(&Default::default(), Gravity::Compensated).unwrap();
    for _ in 0..3 {
        let (ts, tl, l) = measure(&m, 20_000_000);
        println!(
            "dependent chain: scalar rhs {ts:.1} ns; {l}-lane rhs {tl:.1} ns = {:.1} ns per lane ({:.1}x)",
            tl / l as f64,
            ts * l as f64 / tl
        );
    }
}
