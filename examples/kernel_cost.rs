//! What one right-hand side costs, for one trajectory and for a lane group, each as a
//! dependent chain (as the stages of a step are), for the planar and the spatial model:
//! the ceiling of the lane engine's speed-up over the scalar integrator, and the
//! spatial kernel against the planar one.
//!   cargo run --release --example kernel_cost
//! (`L8=1` measures 8 lanes with AVX2 instead: two registers per value.)
use std::hint::black_box;
use std::time::Instant;

use nalgebra::SVector;
use shoulderfire::method::simd::F;
use shoulderfire::models::device::Gas;
use shoulderfire::models::dynamics::Dynamics;
use shoulderfire::models::spatial::Spatial;
use shoulderfire::{Gravity, Planar};

/// A moving state off rest: recoil, pitch (and yaw) and their rates.
fn start<const N: usize>() -> [f64; N] {
    std::array::from_fn(|i| [0.19, 0.01, 0.004, -0.8, 0.2, 0.1][(i % (N / 2)) + if i >= N / 2 { 3 } else { 0 }])
}

/// n dependent evaluations of L lanes; returns a value so nothing is optimized away.
#[inline(always)]
fn lanes<M: Dynamics<N>, const N: usize, const L: usize>(c: &M::Lanes<L>, n: usize) -> f64 {
    let mut y: [[f64; L]; N] = start::<N>().map(|v| [v; L]);
    for _ in 0..n {
        let k = M::rhs_lanes::<L>(black_box(c), Gas::axial(F([1000.0; L])).into(), &y);
        for i in 0..N {
            for l in 0..L {
                y[i][l] += 1e-9 * k[i][l];
            }
        }
    }
    y[1][L - 1]
}

#[inline(always)]
fn scalar<M: Dynamics<N>, const N: usize>(m: &M, n: usize) -> f64 {
    let mut y = SVector::<f64, N>::from(start::<N>());
    for _ in 0..n {
        y += black_box(m).rhs(Gas::axial(1000.0).into(), &y) * 1e-9;
    }
    y[1]
}

/// (scalar ns per evaluation, lane-group ns per evaluation, lanes) with the widest
/// vectors the CPU has, as the engine picks them.
fn measure<M: Dynamics<N>, const N: usize>(m: &M, n: usize) -> (f64, f64, usize) {
    #[inline(always)]
    fn run<M: Dynamics<N>, const N: usize, const L: usize>(m: &M, n: usize) -> (f64, f64, usize) {
        let mut c = M::zero_lanes::<L>();
        for l in 0..L {
            m.set_lane(&mut c, l);
        }
        let t = Instant::now();
        black_box(scalar(m, n));
        let ts = t.elapsed().as_secs_f64() / n as f64;
        let t = Instant::now();
        black_box(lanes::<M, N, L>(&c, n / 4));
        (ts * 1e9, t.elapsed().as_secs_f64() / (n / 4) as f64 * 1e9, L)
    }
    #[cfg(target_arch = "x86_64")]
    {
        #[target_feature(enable = "avx512f")]
        unsafe fn avx512<M: Dynamics<N>, const N: usize>(m: &M, n: usize) -> (f64, f64, usize) {
            run::<M, N, 8>(m, n)
        }
        #[target_feature(enable = "avx2")]
        unsafe fn avx2<M: Dynamics<N>, const N: usize>(m: &M, n: usize) -> (f64, f64, usize) {
            run::<M, N, 4>(m, n)
        }
        if std::arch::is_x86_feature_detected!("avx512f") {
            // SAFETY: the CPU supports AVX-512F, checked just above.
            return unsafe { avx512(m, n) };
        }
        #[target_feature(enable = "avx2")]
        unsafe fn avx2_8<M: Dynamics<N>, const N: usize>(m: &M, n: usize) -> (f64, f64, usize) {
            run::<M, N, 8>(m, n)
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
    run::<M, N, 4>(m, n)
}

fn main() {
    let planar = Planar::new(&Default::default(), Gravity::Compensated).unwrap();
    let spatial = Spatial::new(&Default::default(), Gravity::Compensated).unwrap();
    for _ in 0..3 {
        let (ps, pl, l) = measure(&planar, 20_000_000);
        let (ss, sl, _) = measure(&spatial, 20_000_000);
        println!(
            "dependent chain: planar scalar {ps:.1} ns, {l}-lane {pl:.1} ns = {:.1} ns per lane ({:.2}x); \
             spatial scalar {ss:.1} ns, {l}-lane {sl:.1} ns ({:.2}x); spatial/planar per lane {:.2}",
            pl / l as f64,
            ps * l as f64 / pl,
            ss * l as f64 / sl,
            sl / pl
        );
    }
}
