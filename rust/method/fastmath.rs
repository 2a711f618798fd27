//! sin and cos without a libm call, written branch-free so that a loop over SIMD
//! lanes vectorizes (libm's sincos is a scalar call and was 27 % of a batch profile).
//! fdlibm's kernels (__kernel_sin/__kernel_cos, |error| < 1 ulp on [-pi/4, pi/4])
//! after a Cody-Waite reduction by pi/2 in three parts, exact for |x| < 2^19 pi/2.
//! Larger |x| (never reached by a pitch angle) falls back to the standard library.
//! The same function serves one lane or many, so results are bit-identical.

// The constants are fdlibm's, printed to the digits that define them.
#![allow(clippy::excessive_precision)]

use crate::method::simd::{Real, F};

const INV_PIO2: f64 = std::f64::consts::FRAC_2_PI;
const PIO2_1: f64 = 1.57079632673412561417e+00;
const PIO2_2: f64 = 6.07710050630396597660e-11;
const PIO2_3: f64 = 2.02226624871116645580e-21;
/// Above this |x| the three-part reduction loses exactness.
pub const REDUCTION_LIMIT: f64 = 8.0e5;

const S1: f64 = -1.66666666666666324348e-01;
const S2: f64 = 8.33333333332248946124e-03;
const S3: f64 = -1.98412698298579493134e-04;
const S4: f64 = 2.75573137070700676789e-06;
const S5: f64 = -2.50507602534068634195e-08;
const S6: f64 = 1.58969099521155010221e-10;

const C1: f64 = 4.16666666666666019037e-02;
const C2: f64 = -1.38888888888741095749e-03;
const C3: f64 = 2.48015872894767294178e-05;
const C4: f64 = -2.75573143513906633035e-07;
const C5: f64 = 2.08757232129817482790e-09;
const C6: f64 = -1.13596475577881948265e-11;

/// (sin x, cos x) by polynomial, valid for |x| <= REDUCTION_LIMIT; generic so
/// that one source serves a scalar and SIMD lanes.
#[inline(always)]
pub fn sin_cos_reduced<T: Real>(x: T) -> (T, T) {
    let c = T::splat;
    // Round-to-nearest quadrant; adding 0x1.8p52 forces the rounding without a branch.
    let k = (x * c(INV_PIO2) + c(6755399441055744.0)) - c(6755399441055744.0);
    let r = ((x - k * c(PIO2_1)) - k * c(PIO2_2)) - k * c(PIO2_3);
    let z = r * r;
    let sp = c(S1) + z * (c(S2) + z * (c(S3) + z * (c(S4) + z * (c(S5) + z * c(S6)))));
    let s = r + r * z * sp;
    let hz = c(0.5) * z;
    let w = c(1.0) - hz;
    let cp = c(C1) + z * (c(C2) + z * (c(C3) + z * (c(C4) + z * (c(C5) + z * c(C6)))));
    let co = w + (((c(1.0) - w) - hz) + z * z * cp);
    // Quadrant q = k mod 4 rotates (s, co) by q pi/2. Kept in floating point with
    // selects: AVX2 has no vector f64 -> i64 conversion, and branches stop vectorizing.
    let q = k - c(4.0) * (k * c(0.25)).floor();
    let odd = T::or(q.eq(1.0), q.eq(3.0));
    let a = T::select(odd, co, s);
    let b = T::select(odd, s, co);
    let sin = T::select(q.ge(2.0), -a, a);
    let cos = T::select(T::or(q.eq(1.0), q.eq(2.0)), -b, b);
    (sin, cos)
}

/// (sin x, cos x) for any x; NaN for non-finite x, as the standard library.
#[inline(always)]
pub fn sin_cos(x: f64) -> (f64, f64) {
    if x.abs() <= REDUCTION_LIMIT {
        sin_cos_reduced(x)
    } else {
        sin_cos_std(x)
    }
}

#[cold]
#[inline(never)]
fn sin_cos_std(x: f64) -> (f64, f64) {
    x.sin_cos()
}

/// sin and cos of L lanes: the polynomial everywhere, then the standard library
/// for the (never expected) lanes beyond the reduction's range.
#[inline(always)]
pub fn sin_cos_lanes<const L: usize>(x: F<L>) -> (F<L>, F<L>) {
    let (mut s, mut c) = sin_cos_reduced(x);
    let mut outside = false;
    for l in 0..L {
        outside |= !(x.0[l].abs() <= REDUCTION_LIMIT);
    }
    if outside {
        patch_outside(&x.0, &mut s.0, &mut c.0);
    }
    (s, c)
}

/// Out of line and cold, so the compiler cannot speculate libm calls for every lane.
#[cold]
#[inline(never)]
fn patch_outside<const L: usize>(x: &[f64; L], s: &mut [f64; L], c: &mut [f64; L]) {
    for l in 0..L {
        if !(x[l].abs() <= REDUCTION_LIMIT) {
            (s[l], c[l]) = x[l].sin_cos();
        }
    }
}

/// ln x for x > 0 (normal), relative error < 1e-9: for the step-size controller,
/// a heuristic whose factors need a few digits, not libm's last ulp.
#[inline(always)]
pub fn ln_ctrl(x: f64) -> f64 {
    let bits = x.to_bits();
    // The biased exponent as an f64 through the 2^52 trick (exact for these small
    // integers): an integer-to-float conversion AVX2 has no vector instruction for.
    let mut e = (f64::from_bits(0x4330_0000_0000_0000 | ((bits >> 52) & 0x7ff)) - 4503599627370496.0) - 1023.0;
    let mut m = f64::from_bits((bits & 0x000f_ffff_ffff_ffff) | 0x3ff0_0000_0000_0000);
    if m > std::f64::consts::SQRT_2 {
        m *= 0.5;
        e += 1.0;
    }
    let s = (m - 1.0) / (m + 1.0);
    // 2 atanh(s) = 2 s (1 + s^2/3 + s^4/5 + ... + s^10/11), by Estrin's scheme in t = s^2:
    // a shallow tree of independent products instead of one long chain (the controller's
    // latency is on the engine's critical path).
    let t = s * s;
    let t2 = t * t;
    let t4 = t2 * t2;
    let poly = (1.0 + t * (1.0 / 3.0)) + t2 * (0.2 + t * (1.0 / 7.0)) + t4 * (1.0 / 9.0 + t * (1.0 / 11.0));
    e * std::f64::consts::LN_2 + 2.0 * s * poly
}

/// e^y for -700 < y < 700, relative error < 1e-12 (see [`ln_ctrl`]).
#[inline(always)]
pub fn exp_ctrl(y: f64) -> f64 {
    // Round to nearest without a libm call (0x1.8p52 trick), then Taylor to r^11 by
    // Estrin's scheme (pairs, then powers r^2, r^4, r^8: depth 8, not 22).
    // Round to the nearest integer k by adding 1.5 * 2^52: the sum's low mantissa bits
    // are k itself, so 2^k is built from them without a float-to-integer conversion.
    let shifted = y * std::f64::consts::LOG2_E + 6755399441055744.0;
    let k = shifted - 6755399441055744.0;
    let r = y - k * std::f64::consts::LN_2;
    const C: [f64; 12] = [
        1.0,
        1.0,
        0.5,
        1.0 / 6.0,
        1.0 / 24.0,
        1.0 / 120.0,
        1.0 / 720.0,
        1.0 / 5040.0,
        1.0 / 40320.0,
        1.0 / 362880.0,
        1.0 / 3628800.0,
        1.0 / 39916800.0,
    ];
    let r2 = r * r;
    let r4 = r2 * r2;
    let pair = |i: usize| C[i] + C[i + 1] * r;
    let q0 = pair(0) + r2 * pair(2);
    let q1 = pair(4) + r2 * pair(6);
    let q2 = pair(8) + r2 * pair(10);
    let p = q0 + r4 * (q1 + r4 * q2);
    p * f64::from_bits(shifted.to_bits().wrapping_add(1023) << 52)
}

/// The elementary functions the kernels need, on top of [`Real`]'s arithmetic:
/// implemented here, so this module builds on `simd` and not the other way round.
pub trait Elementary: Real {
    /// (sin, cos), fdlibm-accurate (see [`sin_cos`]).
    fn sin_cos(self) -> (Self, Self);
    /// amp exp(-u rate) by [`exp_small`], exactly 0 where amp is 0 (no exp evaluated
    /// there when no lane needs one).
    fn exp_decay(amp: Self, u: Self, rate: Self) -> Self;
    /// |x|.
    fn abs(self) -> Self;
    /// The square root, correctly rounded (IEEE), so every lane's is the scalar one.
    fn sqrt(self) -> Self;
    /// 2^k for `shifted` = k + 1.5 * 2^52 (an integer k in the low mantissa bits).
    fn pow2_of_shifted(self) -> Self;
}

/// Below this e^y is taken as 0 (e^-708 is the smallest normal's order).
const EXP_FLOOR: f64 = -708.0;

/// e^y for |y| <= 708 within a few ulps (relative error < 8e-16 on the tests' range),
/// 0 below -708, for one value or lanes of them with the same bits: Cody and Waite's
/// two-part ln 2, then Taylor to r^12 on |r| <= ln 2 / 2 (truncation < 2e-16), 2^k from
/// the bits of the rounding (the 1.5 * 2^52 trick: no float-to-integer conversion, which
/// AVX2 lacks).
#[inline(always)]
pub fn exp_small<T: Elementary>(y: T) -> T {
    const LN2_HI: f64 = 6.93147180369123816490e-01;
    const LN2_LO: f64 = 1.90821492927058770002e-10;
    const SHIFT: f64 = 6755399441055744.0;
    let c = T::splat;
    let inside = y.ge(EXP_FLOOR);
    let y = T::select(inside, y, c(EXP_FLOOR));
    let shifted = y * c(std::f64::consts::LOG2_E) + c(SHIFT);
    let k = shifted - c(SHIFT);
    let r = (y - k * c(LN2_HI)) - k * c(LN2_LO);
    let (r2, r4) = (r * r, r * r * (r * r));
    let pair = |a: f64, b: f64| c(a) + c(b) * r;
    let q0 = pair(1.0, 1.0) + r2 * pair(0.5, 1.0 / 6.0);
    let q1 = pair(1.0 / 24.0, 1.0 / 120.0) + r2 * pair(1.0 / 720.0, 1.0 / 5040.0);
    let q2 = pair(1.0 / 40320.0, 1.0 / 362880.0) + r2 * pair(1.0 / 3628800.0, 1.0 / 39916800.0);
    let p = q0 + r4 * (q1 + r4 * (q2 + r4 * c(1.0 / 479001600.0)));
    T::select(inside, p * shifted.pow2_of_shifted(), c(0.0))
}

/// amp exp(-u rate); the lanes whose amp is 0 give exactly 0.
#[inline(always)]
fn exp_decay_of<T: Elementary>(amp: T, u: T, rate: T) -> T {
    T::select(amp.eq(0.0), T::splat(0.0), amp * exp_small((-u) * rate))
}

impl Elementary for f64 {
    #[inline(always)]
    fn sin_cos(self) -> (f64, f64) {
        sin_cos(self)
    }
    #[inline(always)]
    fn exp_decay(amp: f64, u: f64, rate: f64) -> f64 {
        if amp == 0.0 {
            0.0
        } else {
            exp_decay_of(amp, u, rate)
        }
    }
    #[inline(always)]
    fn abs(self) -> f64 {
        f64::abs(self)
    }
    #[inline(always)]
    fn sqrt(self) -> f64 {
        f64::sqrt(self)
    }
    #[inline(always)]
    fn pow2_of_shifted(self) -> f64 {
        f64::from_bits(self.to_bits().wrapping_add(1023) << 52)
    }
}

impl<const L: usize> Elementary for F<L> {
    #[inline(always)]
    fn sin_cos(self) -> (Self, Self) {
        sin_cos_lanes(self)
    }
    #[inline(always)]
    fn exp_decay(amp: Self, u: Self, rate: Self) -> Self {
        if amp.any_nonzero() {
            exp_decay_of(amp, u, rate)
        } else {
            F([0.0; L])
        }
    }
    #[inline(always)]
    fn abs(self) -> Self {
        let mut o = [0.0; L];
        for l in 0..L {
            o[l] = f64::from_bits(self.0[l].to_bits() & !(1u64 << 63));
        }
        F(o)
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        let mut o = [0.0; L];
        for l in 0..L {
            o[l] = self.0[l].sqrt();
        }
        F(o)
    }
    #[inline(always)]
    fn pow2_of_shifted(self) -> Self {
        let mut o = [0.0; L];
        for l in 0..L {
            o[l] = f64::from_bits(self.0[l].to_bits().wrapping_add(1023) << 52);
        }
        F(o)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn controller_ln_and_exp_are_accurate() {
        let mut x = 1e-300;
        while x < 1e300 {
            assert!((ln_ctrl(x) - x.ln()).abs() <= 1e-9 * x.ln().abs().max(1.0), "ln {x}");
            x *= 1.37;
        }
        let mut y = -690.0;
        while y < 690.0 {
            assert!((exp_ctrl(y) / y.exp() - 1.0).abs() < 1e-12, "exp {y}");
            y += 0.173;
        }
    }

    #[test]
    fn exp_small_is_within_a_few_ulps_and_lanes_keep_its_bits() {
        let mut y = -708.0;
        while y <= 708.0 {
            let (got, want) = (exp_small(y), y.exp());
            assert!(((got - want) / want).abs() < 8e-16, "exp({y}): {got} vs {want}");
            y += 0.0137;
        }
        assert_eq!((exp_small(-709.0), exp_small(-1e300), exp_small(0.0)), (0.0, 0.0, 1.0));
        let ys = [-3.1, -0.2, 0.0, -800.0];
        let lanes = exp_small(F(ys));
        for l in 0..4 {
            assert_eq!(lanes.0[l].to_bits(), exp_small(ys[l]).to_bits());
        }
        let (amp, u, rate) = (F([0.0, 2.0, 0.0, -1.5]), F([1.0, 0.3, 9.0, 0.1]), F([900.0; 4]));
        let d = F::<4>::exp_decay(amp, u, rate);
        for l in 0..4 {
            assert_eq!(d.0[l].to_bits(), f64::exp_decay(amp.0[l], u.0[l], rate.0[l]).to_bits());
        }
    }

    fn ulps(a: f64, b: f64) -> f64 {
        if a == b {
            return 0.0;
        }
        let scale = b.abs().max(f64::MIN_POSITIVE);
        let ulp = f64::EPSILON * 2f64.powi(scale.log2().floor() as i32);
        (a - b).abs() / ulp
    }

    #[test]
    fn matches_the_standard_library_to_two_ulp() {
        let mut worst: f64 = 0.0;
        let mut x = -20.0;
        while x < 20.0 {
            let (s, c) = sin_cos(x);
            let (s0, c0) = x.sin_cos();
            // Near a zero of sin or cos, compare absolutely (relative ulps blow up).
            let es = if s0.abs() > 1e-3 { ulps(s, s0) } else { (s - s0).abs() / f64::EPSILON };
            let ec = if c0.abs() > 1e-3 { ulps(c, c0) } else { (c - c0).abs() / f64::EPSILON };
            worst = worst.max(es).max(ec);
            x += 0.000_731;
        }
        assert!(worst <= 2.0, "worst error {worst} ulp");
        for x in [0.0, 1e-300, -1e-8, 1e-3, std::f64::consts::FRAC_PI_4, 3.0e5, -7.9e5] {
            let (s, c) = sin_cos(x);
            let (s0, c0) = x.sin_cos();
            assert!((s - s0).abs() <= 4.0 * f64::EPSILON * s0.abs().max(1e-300) + 1e-16 * (x.abs() > 1.0) as u8 as f64);
            assert!((c - c0).abs() <= 4.0 * f64::EPSILON + 1e-16 * (x.abs() > 1.0) as u8 as f64);
        }
        assert!(sin_cos(f64::NAN).0.is_nan() && sin_cos(f64::INFINITY).1.is_nan());
        assert_eq!(sin_cos(1e9), 1e9f64.sin_cos());
        // Lanes give the scalar's bits.
        let xs = [0.3, -2.9, 1e6, f64::NAN];
        let (s, c) = sin_cos_lanes(F(xs));
        for l in 0..4 {
            let (s1, c1) = sin_cos(xs[l]);
            assert_eq!((s.0[l].to_bits(), c.0[l].to_bits()), (s1.to_bits(), c1.to_bits()));
        }
    }
}
