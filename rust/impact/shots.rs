//! P(hit) of single shots on a target of rectangles (a silhouette's parts, not
//! overlapping): shot i lands normally about its point with its own sds (h, v), so it hits
//! with sum_m [Phi((h1 - h)/s_h) - Phi((h0 - h)/s_h)] [the same in v]. The closed form of
//! every shot of a range card (its shared errors widen each shot's sds) and of the Monte
//! Carlo's hit outputs; eight shots at a time in SIMD lanes, Phi at each distinct edge once.

use rayon::prelude::*;

use crate::error::CoreError;
use crate::impact::hits::{interval, Axis};
use crate::impact::normal::phi_coherent;
use crate::method::simd::F;

/// Shots per pass: one AVX-512 register of f64, two AVX2 ones.
const PASS: usize = 8;
/// Shots per parallel task.
const TASK: usize = 4096;

/// `out[i]` = P(shot i hits the union of `rects`) for shots at `points` (n, 2: h, v, m)
/// with sds `sd` (n, 2, m, >= 0; 0: the point itself, on the closed rectangle; +inf: a
/// miss). A non-finite point gives NaN. `rects` (parts, 4): h_lo, h_hi, v_lo, v_hi (m).
pub fn shot_probabilities(points: &[f64], sd: &[f64], rects: &[f64], out: &mut [f64]) -> Result<(), CoreError> {
    let n = out.len();
    let bad = |what: &str| Err(CoreError::InvalidInput(format!("shot probabilities: {what}")));
    if points.len() != 2 * n || sd.len() != 2 * n {
        return bad("`points` and `sd` need (shots, 2) values, `out` one per shot");
    }
    if rects.is_empty() || rects.len() % 4 != 0 {
        return bad("`rects` needs (parts >= 1, 4) values");
    }
    if let Some(i) = sd.iter().position(|s| s.is_nan() || *s < 0.0) {
        return bad(&format!("the shots' sds must be >= 0 (m): `sd` must be >= 0, got {} for shot {}", sd[i], i / 2));
    }
    let (h_axis, v_axis) = (Axis::of(rects, 0), Axis::of(rects, 2));
    out.par_chunks_mut(TASK).enumerate().for_each(|(t, o)| {
        let at = t * TASK;
        let (p, s) = (&points[2 * at..2 * (at + o.len())], &sd[2 * at..2 * (at + o.len())]);
        task(p, s, rects, &h_axis, &v_axis, o);
    });
    Ok(())
}

fn task(points: &[f64], sd: &[f64], rects: &[f64], h: &Axis, v: &Axis, out: &mut [f64]) {
    #[inline(always)]
    fn run(points: &[f64], sd: &[f64], rects: &[f64], h: &Axis, v: &Axis, out: &mut [f64]) {
        // Phi at each distinct edge of each axis, for the shots of one pass.
        let mut phis = vec![F([0.0; PASS]); h.edges.len() + v.edges.len()];
        for (i, o) in out.chunks_mut(PASS).enumerate() {
            let a = i * PASS;
            let (p, s) = (&points[2 * a..2 * (a + o.len())], &sd[2 * a..2 * (a + o.len())]);
            pass(p, s, rects, h, v, &mut phis, o);
        }
    }
    crate::on_widest_vectors!(run(points: &[f64], sd: &[f64], rects: &[f64], h: &Axis, v: &Axis, out: &mut [f64]) -> ())
}

/// Up to PASS shots: in lanes when every sd is positive (a short pass padded with its
/// first shot), else shot by shot through [`interval`] (its sd = 0 indicator). The same
/// operations in the same order either way.
#[inline(always)]
fn pass(points: &[f64], sd: &[f64], rects: &[f64], h: &Axis, v: &Axis, phis: &mut [F<PASS>], out: &mut [f64]) {
    let n = out.len();
    if sd.contains(&0.0) {
        for (i, o) in out.iter_mut().enumerate() {
            let (ph, pv, sh, sv) = (points[2 * i], points[2 * i + 1], sd[2 * i], sd[2 * i + 1]);
            let mut prob = 0.0;
            for r in rects.chunks(4) {
                prob += interval(r[0] - ph, r[1] - ph, sh) * interval(r[2] - pv, r[3] - pv, sv);
            }
            *o = clamp01(prob);
        }
        return;
    }
    // (A plain loop: `array::from_fn` would not be inlined into the vector context.)
    let mut cols = [[0.0; PASS]; 4];
    for l in 0..PASS {
        let i = if l < n { l } else { 0 };
        cols[0][l] = points[2 * i];
        cols[1][l] = points[2 * i + 1];
        cols[2][l] = sd[2 * i];
        cols[3][l] = sd[2 * i + 1];
    }
    let (ph, pv, sh, sv) = (F(cols[0]), F(cols[1]), F(cols[2]), F(cols[3]));
    let (phis_h, phis_v) = phis.split_at_mut(h.edges.len());
    for (f, &e) in phis_h.iter_mut().zip(&h.edges) {
        *f = phi_coherent((F([e; PASS]) - ph) / sh);
    }
    for (f, &e) in phis_v.iter_mut().zip(&v.edges) {
        *f = phi_coherent((F([e; PASS]) - pv) / sv);
    }
    let mut prob = F([0.0; PASS]);
    for (&(h0, h1), &(v0, v1)) in h.at.iter().zip(&v.at) {
        prob = prob + (phis_h[h1] - phis_h[h0]) * (phis_v[v1] - phis_v[v0]);
    }
    for (o, p) in out.iter_mut().zip(prob.0) {
        *o = clamp01(p);
    }
}

/// p clamped to [0, 1] (rounding can leave a sum a hair outside); NaN stays NaN.
#[inline(always)]
fn clamp01(p: f64) -> f64 {
    p.clamp(0.0, 1.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lanes_and_the_sd_zero_path_are_the_plain_sum_of_intervals() {
        let rects = [-0.2, 0.2, -0.8, -0.04, -0.25, 0.25, -0.04, 0.62, -0.11, 0.11, 0.62, 0.88];
        let n = 21;
        let points: Vec<f64> = (0..2 * n).map(|i| 0.37 * ((i * 7919) % 23) as f64 / 23.0 - 0.15).collect();
        let mut sd: Vec<f64> = (0..2 * n).map(|i| 0.02 + 0.3 * ((i * 104729) % 17) as f64 / 17.0).collect();
        sd[2 * 17] = 0.0; // one pass takes the shot-by-shot path
        let mut points = points;
        points[2 * 3] = f64::NAN;
        points[2 * 5 + 1] = f64::INFINITY;
        let mut out = vec![0.0; n];
        shot_probabilities(&points, &sd, &rects, &mut out).unwrap();
        for i in 0..n {
            let (ph, pv, sh, sv) = (points[2 * i], points[2 * i + 1], sd[2 * i], sd[2 * i + 1]);
            let mut want = 0.0;
            for r in rects.chunks(4) {
                want += interval(r[0] - ph, r[1] - ph, sh) * interval(r[2] - pv, r[3] - pv, sv);
            }
            let want = clamp01(want);
            assert!(out[i].to_bits() == want.to_bits(), "shot {i}: {} vs {want}", out[i]);
        }
        assert!(out[3].is_nan() && out[5] == 0.0);
        let err = shot_probabilities(&points, &[-1.0; 42], &rects, &mut out).unwrap_err();
        assert!(format!("{err}").contains("`sd` must be >= 0"), "{err}");
    }
}
