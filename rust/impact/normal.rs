//! The standard normal CDF Phi for the hit kernel, written branch-free so that a loop over
//! many arguments runs in SIMD lanes (the hit sum evaluates Phi at every target edge for
//! every shot and shift node: most of a range card's time, issue 38).
//!
//! Phi(x) = erfc(-x / sqrt 2) / 2 with FreeBSD's (fdlibm's) erfc: its rational
//! approximations on |u| < 0.84375, < 1.25, < 1/0.35 and beyond, every region evaluated
//! for every value and the wanted one selected, and exp(-u^2 - 0.5625 + R/S) taken as one
//! exp (fdlibm splits it in two to keep the last bits of u^2; here they cost a relative
//! error of at most a few 1e-15 in the far tail, checked against libm in the tests) by a
//! polynomial that vectorises.

// fdlibm's coefficients are kept digit for digit as published (s_erf.c).
#![allow(clippy::excessive_precision)]

use crate::method::fastmath::{exp_small, Elementary};
use crate::method::simd::{Real, F};

/// From +-8.5 sd on Phi is taken as 1 or 0 (Phi(-8.5) = 9.5e-18).
const TAIL: f64 = 8.5;

// fdlibm's coefficients (s_erf.c), as in the libm crate.
const ERX: f64 = 8.45062911510467529297e-01;
const PP: [f64; 5] = [
    1.28379167095512558561e-01,
    -3.25042107247001499370e-01,
    -2.84817495755985104766e-02,
    -5.77027029648944159157e-03,
    -2.37630166566501626084e-05,
];
const QQ: [f64; 6] = [
    1.0,
    3.97917223959155352819e-01,
    6.50222499887672944485e-02,
    5.08130628187576562776e-03,
    1.32494738004321644526e-04,
    -3.96022827877536812320e-06,
];
const PA: [f64; 7] = [
    -2.36211856075265944077e-03,
    4.14856118683748331666e-01,
    -3.72207876035701323847e-01,
    3.18346619901161753674e-01,
    -1.10894694282396677476e-01,
    3.54783043256182359371e-02,
    -2.16637559486879084300e-03,
];
const QA: [f64; 7] = [
    1.0,
    1.06420880400844228286e-01,
    5.40397917702171048937e-01,
    7.18286544141962662868e-02,
    1.26171219808761642112e-01,
    1.36370839120290507362e-02,
    1.19844998467991074170e-02,
];
const RA: [f64; 8] = [
    -9.86494403484714822705e-03,
    -6.93858572707181764372e-01,
    -1.05586262253232909814e+01,
    -6.23753324503260060396e+01,
    -1.62396669462573470355e+02,
    -1.84605092906711035994e+02,
    -8.12874355063065934246e+01,
    -9.81432934416914548592e+00,
];
const SA: [f64; 9] = [
    1.0,
    1.96512716674392571292e+01,
    1.37657754143519042600e+02,
    4.34565877475229228821e+02,
    6.45387271733267880336e+02,
    4.29008140027567833386e+02,
    1.08635005541779435134e+02,
    6.57024977031928170135e+00,
    -6.04244152148580987438e-02,
];
const RB: [f64; 7] = [
    -9.86494292470009928597e-03,
    -7.99283237680523006574e-01,
    -1.77579549177547519889e+01,
    -1.60636384855821916062e+02,
    -6.37566443368389627722e+02,
    -1.02509513161107724954e+03,
    -4.83519191608651397019e+02,
];
const SB: [f64; 8] = [
    1.0,
    3.03380607434824582924e+01,
    3.25792512996573918826e+02,
    1.53672958608443695994e+03,
    3.19985821950859553908e+03,
    2.55305040643316442583e+03,
    4.74528541206955367215e+02,
    -2.24409524465858183362e+01,
];

/// c[0] + c[1] x + ... by Horner's rule.
#[inline(always)]
fn poly<T: Real, const N: usize>(c: &[f64; N], x: T) -> T {
    let mut p = T::splat(c[N - 1]);
    for i in (0..N - 1).rev() {
        p = T::splat(c[i]) + x * p;
    }
    p
}

/// Phi(x), the standard normal CDF, for one value or lanes of them, branch-free (every
/// region of erfc computed, the right one selected, one division for the ratio):
/// relative error below 1e-14 against libm (the far tail pays for the one exp; 9e-15 at
/// worst in the tests).
#[inline(always)]
pub fn phi_lanes<T: Elementary>(x: T) -> T {
    phi_regions(x, |_, _, _| true)
}

/// [`phi_lanes`] computing only the regions of erfc that some lane falls in (none for
/// lanes in the tails): the same bits, as every lane's value comes from its own region's
/// formula and the selects between them. Lanes that are rows of one batch at the same
/// shot, edge and node (the hit kernel's) mostly share a region, so this does about one
/// region's work instead of four.
#[inline(always)]
pub fn phi_coherent<const L: usize>(x: F<L>) -> F<L> {
    phi_regions(x, |r: F<L>, lo, hi| {
        // One OR over the lanes' comparisons (vectorises; `any` would branch per lane).
        let mut any = false;
        for v in r.0 {
            any |= (v >= lo) & (v < hi);
        }
        any
    })
}

/// Phi by fdlibm's erfc regions, each computed only where `need(r, lo, hi)` says that some
/// lane's |u| (in `r`; NaN for a lane in the tails) lies in [lo, hi).
#[inline(always)]
fn phi_regions<T: Elementary>(x: T, need: impl Fn(T, f64, f64) -> bool) -> T {
    let c = T::splat;
    // x >= TAIL and x <= -TAIL (`ge` is the one comparison the lanes have).
    let (above, below) = (x.ge(TAIL), (-x).ge(TAIL));
    let saturated = T::or(above, below);
    // The tails' values: 1 above, 0 below; NaN stays NaN (both comparisons fail).
    let tails = |p: T| T::select(above, c(1.0), T::select(below, c(0.0), p));
    // erfc(u) with u = -x / sqrt 2, x clamped so that every region stays finite.
    let xc = T::select(above, c(TAIL), T::select(below, c(-TAIL), x));
    let u = c(-std::f64::consts::FRAC_1_SQRT_2) * xc;
    let a = u.abs();
    let r = T::select(saturated, c(f64::NAN), a);
    if !need(r, 0.0, f64::INFINITY) {
        return tails(x);
    }
    let (far_edge, unused) = (1.0 / 0.35, || (c(1.0), c(1.0)));
    // |u| < 0.84375: erf(u) = u + u P(u^2)/Q(u^2).
    let z = u * u;
    let (n_small, d_small) = if need(r, 0.0, 0.84375) { (poly(&PP, z), poly(&QQ, z)) } else { unused() };
    // 0.84375 <= |u| < 1.25: erf(|u|) = ERX + P(s)/Q(s), s = |u| - 1.
    let s = a - c(1.0);
    let (n_mid, d_mid) = if need(r, 0.84375, 1.25) { (poly(&PA, s), poly(&QA, s)) } else { unused() };
    // |u| >= 1.25: erfc(|u|) = exp(-u^2 - 0.5625 + R(t)/S(t)) / |u|, t = 1/u^2, with
    // fdlibm's second pair past 1/0.35.
    let any_far = need(r, 1.25, f64::INFINITY);
    let w = if any_far { c(1.0) / T::select(a.ge(1.25), a, c(1.25)) } else { c(1.0) };
    let t = w * w;
    let far = a.ge(far_edge);
    let (n_far, d_far) = match (any_far && need(r, 1.25, far_edge), any_far && need(r, far_edge, f64::INFINITY)) {
        (true, true) => (T::select(far, poly(&RB, t), poly(&RA, t)), T::select(far, poly(&SB, t), poly(&SA, t))),
        (true, false) => (poly(&RA, t), poly(&SA, t)),
        (false, true) => (poly(&RB, t), poly(&SB, t)),
        (false, false) => unused(),
    };
    let (not_small, not_mid) = (a.ge(0.84375), a.ge(1.25));
    let num = T::select(not_mid, n_far, T::select(not_small, n_mid, n_small));
    let den = T::select(not_mid, d_far, T::select(not_small, d_mid, d_small));
    let ratio = num / den;
    let erfc_small = T::select(u.ge(0.25), c(0.5) - (u - c(0.5) + u * ratio), c(1.0) - (u + u * ratio));
    // erfc(|u|), mirrored for u <= 0: erfc(u) = 2 - erfc(|u|).
    let tail = if any_far { exp_small(-(a * a) - c(0.5625) + ratio) * w } else { c(0.0) };
    let erfc_abs = T::select(not_mid, tail, c(1.0 - ERX) - ratio);
    let erfc_big = T::select((-u).ge(0.0), c(2.0) - erfc_abs, erfc_abs);
    let p = c(0.5) * T::select(not_small, erfc_big, erfc_small);
    // From the tails on Phi is 0 or 1 (Phi(8.5) is 1 to the last bit, Phi(-8.5) 9.5e-18).
    tails(p)
}

/// [`phi_lanes`] of one value.
#[inline(always)]
pub fn phi(x: f64) -> f64 {
    phi_lanes(x)
}

/// Values per pass of [`phi_of_offsets`]: a whole number of vectors (8 = one AVX-512
/// register, two AVX2 ones), so that no value falls to a scalar remainder loop.
const CHUNK: usize = 8;

/// `out[i] = phi((edge - centres[i]) / sd)` for every i (sd > 0): in passes of
/// [`CHUNK`] values (the last padded), on the CPU's widest vectors (AVX-512, AVX2, else
/// SSE2); the same bits on each, and as [`phi`] value by value. (What `benches/engine.rs`
/// and `examples/phi_cost.rs` time per value; the kernels call [`phi_coherent`] on their
/// own lanes.)
pub fn phi_of_offsets(edge: f64, centres: &[f64], sd: f64, out: &mut [f64]) {
    #[inline(always)]
    fn pass(edge: f64, c: &[f64; CHUNK], sd: f64) -> [f64; CHUNK] {
        // Lanes (`F`, every operation a loop LLVM packs), not a loop over a scalar Phi,
        // whose selects the vectoriser turns back into branches.
        phi_coherent((F([edge; CHUNK]) - F(*c)) / F([sd; CHUNK])).0
    }
    #[inline(always)]
    fn run(edge: f64, centres: &[f64], sd: f64, out: &mut [f64]) {
        let mut cs = centres.chunks_exact(CHUNK);
        let mut os = out.chunks_exact_mut(CHUNK);
        for (c, o) in (&mut cs).zip(&mut os) {
            o.copy_from_slice(&pass(edge, c.try_into().expect("a whole chunk"), sd));
        }
        let rest = cs.remainder();
        if let Some(&first) = rest.first() {
            let mut c = [first; CHUNK];
            c[..rest.len()].copy_from_slice(rest);
            os.into_remainder().copy_from_slice(&pass(edge, &c, sd)[..rest.len()]);
        }
    }
    crate::on_widest_vectors!(run(edge: f64, centres: &[f64], sd: f64, out: &mut [f64]) -> ())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// libm's Phi (fdlibm's erfc with its two-exp tail): the reference.
    fn phi_libm(x: f64) -> f64 {
        0.5 * libm::erfc(-std::f64::consts::FRAC_1_SQRT_2 * x)
    }

    #[test]
    fn phi_is_libms_to_a_few_ulps_everywhere() {
        let mut worst = 0.0_f64;
        // Every region's interior and every boundary of fdlibm's, both signs, the tails.
        let n = 200_001;
        for i in 0..n {
            let x = -9.0 + 18.0 * i as f64 / (n - 1) as f64;
            let (got, want) = (phi(x), phi_libm(x));
            let rel = if want == 0.0 { got.abs() } else { ((got - want) / want).abs() };
            let rel = if x.abs() > TAIL { got - if x > 0.0 { 1.0 } else { 0.0 } } else { rel };
            worst = worst.max(rel.abs());
        }
        assert!(worst < 1e-14, "worst relative error {worst:e}");
        for b in [0.84375, 1.25, 1.0 / 0.35, 0.25] {
            for x in [b, -b].map(|u: f64| -u * std::f64::consts::SQRT_2) {
                for y in [x, f64::from_bits(x.to_bits() + 1), f64::from_bits(x.to_bits() - 1)] {
                    assert!(((phi(y) - phi_libm(y)) / phi_libm(y)).abs() < 1e-15, "at {y}");
                }
            }
        }
        assert_eq!(
            (phi(0.0), phi(9.0), phi(-9.0), phi(f64::INFINITY), phi(f64::NEG_INFINITY)),
            (0.5, 1.0, 0.0, 1.0, 0.0)
        );
    }

    /// Lanes all in one region, spread over several, in the tails and NaN: the regions a
    /// lane does not need skipped, the same bits as every region computed.
    #[test]
    fn phi_of_the_needed_regions_is_phi_of_all_to_the_bit() {
        let mut seed = 12345u64;
        let mut uniform = || {
            seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        for spread in [1e-3, 0.1, 1.0, 4.0, 20.0] {
            for _ in 0..4000 {
                let centre = -10.0 + 20.0 * uniform();
                let x = F::<8>(std::array::from_fn(|_| centre + spread * (uniform() - 0.5)));
                let (got, want) = (phi_coherent(x), phi_lanes(x));
                for l in 0..8 {
                    assert_eq!(got.0[l].to_bits(), want.0[l].to_bits(), "at {}", x.0[l]);
                }
            }
        }
        let odd = F::<4>([f64::NAN, 9.0, -9.0, 0.3]);
        let got = phi_coherent(odd);
        assert!(got.0[0].is_nan());
        assert_eq!([got.0[1], got.0[2], got.0[3]], [1.0, 0.0, phi(0.3)]);
        assert!(phi_coherent(F::<4>([f64::NAN; 4])).0.iter().all(|v| v.is_nan()));
    }

    #[test]
    fn the_vector_loop_is_the_scalar_phi_to_the_bit() {
        let centres: Vec<f64> = (0..37).map(|i| 0.37 * i as f64 - 6.0).collect();
        let mut out = vec![0.0; centres.len()];
        phi_of_offsets(0.4, &centres, 0.3, &mut out);
        for (o, c) in out.iter().zip(&centres) {
            assert_eq!(o.to_bits(), phi((0.4 - c) / 0.3).to_bits());
        }
    }
}
