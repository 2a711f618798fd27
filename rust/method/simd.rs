//! A minimal lane-wise number type for the hot kernels. `F<L>` holds L f64 lanes;
//! every operator is a loop over the lanes, which LLVM turns into packed vector
//! instructions. The kernels are written once, generic over [`Real`] (and the
//! elementary functions of [`crate::method::fastmath::Elementary`]), and run on
//! `f64` (one trajectory) and on `F<L>` (L trajectories) with the same operations
//! in the same order, so each lane's result is bit-identical to the scalar one.

use std::ops::{Add, Div, Mul, Neg, Sub};

/// What the kernels need of a number: IEEE arithmetic, floor, comparisons that
/// give a mask, and a bitwise select.
pub trait Real:
    Copy + Add<Output = Self> + Sub<Output = Self> + Mul<Output = Self> + Div<Output = Self> + Neg<Output = Self>
{
    type Mask: Copy;
    fn splat(v: f64) -> Self;
    fn floor(self) -> Self;
    fn eq(self, v: f64) -> Self::Mask;
    fn ge(self, v: f64) -> Self::Mask;
    fn or(a: Self::Mask, b: Self::Mask) -> Self::Mask;
    /// `a` where `m` is set, else `b`.
    fn select(m: Self::Mask, a: Self, b: Self) -> Self;
    /// Whether any lane is non-zero (a uniform branch for work most groups skip).
    fn any_nonzero(self) -> bool;
}

impl Real for f64 {
    type Mask = bool;
    #[inline(always)]
    fn splat(v: f64) -> Self {
        v
    }
    #[inline(always)]
    fn floor(self) -> Self {
        f64::floor(self)
    }
    #[inline(always)]
    fn eq(self, v: f64) -> bool {
        self == v
    }
    #[inline(always)]
    fn ge(self, v: f64) -> bool {
        self >= v
    }
    #[inline(always)]
    fn or(a: bool, b: bool) -> bool {
        a | b
    }
    #[inline(always)]
    fn select(m: bool, a: f64, b: f64) -> f64 {
        if m {
            a
        } else {
            b
        }
    }
    #[inline(always)]
    fn any_nonzero(self) -> bool {
        self != 0.0
    }
}

/// Call `run(args)` compiled for the CPU's widest vectors: AVX-512, else AVX2, else the
/// build's baseline (SSE2 on x86-64), picked at run time. `run` must be
/// `#[inline(always)]`, so that its loops vectorise under each target; with no fused
/// multiply-adds its bits are the same on each. (The lane engine picks its lane count
/// too, so it dispatches itself: `solve::lanes::solve_rows`.)
#[macro_export]
macro_rules! on_widest_vectors {
    ($run:ident($($arg:ident: $ty:ty),* $(,)?) -> $ret:ty) => {{
        #[cfg(target_arch = "x86_64")]
        {
            #[target_feature(enable = "avx512f")]
            unsafe fn avx512($($arg: $ty),*) -> $ret {
                $run($($arg),*)
            }
            #[target_feature(enable = "avx2")]
            unsafe fn avx2($($arg: $ty),*) -> $ret {
                $run($($arg),*)
            }
            if std::arch::is_x86_feature_detected!("avx512f") {
                // SAFETY: the CPU supports AVX-512F, checked just above.
                unsafe { avx512($($arg),*) }
            } else if std::arch::is_x86_feature_detected!("avx2") {
                // SAFETY: the CPU supports AVX2, checked just above.
                unsafe { avx2($($arg),*) }
            } else {
                $run($($arg),*)
            }
        }
        #[cfg(not(target_arch = "x86_64"))]
        {
            $run($($arg),*)
        }
    }};
}

/// L lanes of f64.
#[derive(Debug, Clone, Copy, PartialEq)]
#[repr(transparent)]
pub struct F<const L: usize>(pub [f64; L]);

macro_rules! lanewise {
    ($trait:ident, $method:ident, $op:tt) => {
        impl<const L: usize> $trait for F<L> {
            type Output = Self;
            #[inline(always)]
            fn $method(self, rhs: Self) -> Self {
                let mut out = [0.0; L];
                for l in 0..L {
                    out[l] = self.0[l] $op rhs.0[l];
                }
                F(out)
            }
        }
    };
}
lanewise!(Add, add, +);
lanewise!(Sub, sub, -);
lanewise!(Mul, mul, *);
lanewise!(Div, div, /);

impl<const L: usize> Neg for F<L> {
    type Output = Self;
    #[inline(always)]
    fn neg(self) -> Self {
        let mut out = [0.0; L];
        for l in 0..L {
            out[l] = -self.0[l];
        }
        F(out)
    }
}

impl<const L: usize> Real for F<L> {
    /// All-ones or all-zeros bit masks per lane (what a vector compare gives).
    type Mask = [u64; L];
    #[inline(always)]
    fn splat(v: f64) -> Self {
        F([v; L])
    }
    #[inline(always)]
    fn floor(self) -> Self {
        let mut out = [0.0; L];
        for l in 0..L {
            out[l] = self.0[l].floor();
        }
        F(out)
    }
    #[inline(always)]
    fn eq(self, v: f64) -> [u64; L] {
        let mut m = [0; L];
        for l in 0..L {
            m[l] = if self.0[l] == v { u64::MAX } else { 0 };
        }
        m
    }
    #[inline(always)]
    fn ge(self, v: f64) -> [u64; L] {
        let mut m = [0; L];
        for l in 0..L {
            m[l] = if self.0[l] >= v { u64::MAX } else { 0 };
        }
        m
    }
    #[inline(always)]
    fn or(a: [u64; L], b: [u64; L]) -> [u64; L] {
        let mut m = [0; L];
        for l in 0..L {
            m[l] = a[l] | b[l];
        }
        m
    }
    #[inline(always)]
    fn select(m: [u64; L], a: Self, b: Self) -> Self {
        let mut out = [0.0; L];
        for l in 0..L {
            out[l] = f64::from_bits((a.0[l].to_bits() & m[l]) | (b.0[l].to_bits() & !m[l]));
        }
        F(out)
    }
    #[inline(always)]
    fn any_nonzero(self) -> bool {
        // x != 0 is a non-zero magnitude (NaN included): OR the lanes' bits, drop the sign
        // (one vector OR and test instead of L compares).
        let mut bits = 0u64;
        for l in 0..L {
            bits |= self.0[l].to_bits();
        }
        bits & !(1u64 << 63) != 0
    }
}
