//! P(k hits) per burst when the burst's shots share a normal shift (aim and wind
//! errors): the hot loop of the range card (docs/model.md, "Error budget and hit
//! probability at range").
//!
//! Given the shift S = (S_h, S_v), shot k lands normally about its mean point plus S
//! with its own sds (s_h, s_v), independent of the others, so it hits a union of
//! rectangles with the exact probability
//! p_k(S) = sum_m [Phi((h1 - mu_h - S_h)/s_h) - Phi((h0 - ...)/s_h)] [the same in v],
//! and the count of hits is Poisson-binomial in p_1(S) .. p_K(S). The caller gives a
//! tensor rule per row (shift nodes and weights per axis); this kernel sums the
//! Poisson-binomial over it. The per-axis factors are computed once per (shot, part,
//! node), so a node pair costs K M multiply-adds plus the K^2/2 of the recursion.

use crate::error::CoreError;
use crate::impact::normal::{phi, phi_of_offsets};
use rayon::prelude::*;

/// Node pairs lighter than this are skipped: the outer Gauss-Hermite nodes' products
/// (their sum over the skipped pairs bounds the change, < 1e-13).
const NEGLIGIBLE_WEIGHT: f64 = 1e-16;

/// One batch of bursts, every array row-major.
pub struct HitProblem<'a> {
    /// Each shot's mean impact point (rows, rounds, 2): h, v (m).
    pub means: &'a [f64],
    /// Each row's per-shot sds (rows, 2): h, v (m, >= 0; 0 = the point itself).
    pub shot_sd: &'a [f64],
    /// Shift nodes (m) and weights per axis, (rows, n_h) and (rows, n_v).
    pub nodes_h: &'a [f64],
    pub weights_h: &'a [f64],
    pub nodes_v: &'a [f64],
    pub weights_v: &'a [f64],
    /// The target: rectangles (parts, 4) of h_lo, h_hi, v_lo, v_hi (m), not overlapping.
    pub rects: &'a [f64],
    pub rows: usize,
    pub rounds: usize,
}

/// P(lo <= X <= hi) for X ~ N(0, sd^2); sd = 0: the closed interval's indicator.
pub(super) fn interval(lo: f64, hi: f64, sd: f64) -> f64 {
    if sd > 0.0 {
        phi(hi / sd) - phi(lo / sd)
    } else if lo <= 0.0 && hi >= 0.0 {
        1.0
    } else {
        0.0
    }
}

/// One axis of the target: its parts' edges there (h: offset 0, v: offset 2 of each
/// rectangle), the distinct ones listed once (a silhouette's stacked parts share them) with
/// each part's (low, high) index among them.
pub(super) struct Axis<'a> {
    rects: &'a [f64],
    offset: usize,
    pub(super) edges: Vec<f64>,
    pub(super) at: Vec<(usize, usize)>,
}

impl<'a> Axis<'a> {
    pub(super) fn of(rects: &'a [f64], offset: usize) -> Self {
        let mut edges: Vec<f64> = Vec::new();
        let mut index = |e: f64| match edges.iter().position(|&x| x == e) {
            Some(i) => i,
            None => {
                edges.push(e);
                edges.len() - 1
            }
        };
        let at = rects.chunks(4).map(|r| (index(r[offset]), index(r[offset + 1]))).collect();
        Axis { rects, offset, edges, at }
    }

    /// Each part's factor at every centre `c` of `centres` (shots x nodes, `nodes` per
    /// shot): P(lo - c <= X <= hi - c) with X ~ N(0, sd^2), given to `put(part, shot,
    /// node, factor)`. Phi at each distinct edge once, over every shot's centres at a time
    /// (`phis`: edges x centres, one SIMD loop); the same operations, and bits, as
    /// [`interval`] part by part.
    fn factors(
        &self,
        centres: &[f64],
        nodes: usize,
        sd: f64,
        phis: &mut [f64],
        mut put: impl FnMut(usize, usize, usize, f64),
    ) {
        let n = centres.len();
        if sd > 0.0 {
            for (q, &e) in self.edges.iter().enumerate() {
                phi_of_offsets(e, centres, sd, &mut phis[q * n..(q + 1) * n]);
            }
            for (m, &(lo, hi)) in self.at.iter().enumerate() {
                let (plo, phi_) = (&phis[lo * n..(lo + 1) * n], &phis[hi * n..(hi + 1) * n]);
                for (shot, (plo, phi_)) in plo.chunks(nodes).zip(phi_.chunks(nodes)).enumerate() {
                    for i in 0..nodes {
                        put(m, shot, i, phi_[i] - plo[i]);
                    }
                }
            }
        } else {
            for (idx, &c) in centres.iter().enumerate() {
                for (m, r) in self.rects.chunks(4).enumerate() {
                    put(m, idx / nodes, idx % nodes, interval(r[self.offset] - c, r[self.offset + 1] - c, sd));
                }
            }
        }
    }
}

impl HitProblem<'_> {
    fn check(&self) -> Result<(usize, usize, usize), CoreError> {
        let (n, k) = (self.rows, self.rounds);
        let parts = self.rects.len() / 4;
        let nh = self.nodes_h.len().checked_div(n).unwrap_or(0);
        let nv = self.nodes_v.len().checked_div(n).unwrap_or(0);
        let bad = |what: &str| Err(CoreError::InvalidInput(format!("hit statistics: {what}")));
        if k == 0 || self.means.len() != n * k * 2 || self.shot_sd.len() != n * 2 {
            return bad("`means` needs (rows, rounds, 2) and `shot_sd` (rows, 2) values");
        }
        if self.rects.len() != parts * 4 || parts == 0 {
            return bad("`rects` needs (parts >= 1, 4) values");
        }
        if n > 0 && (nh == 0 || nv == 0 || self.nodes_h.len() != n * nh || self.nodes_v.len() != n * nv) {
            return bad("the nodes need (rows, n) values per axis");
        }
        if self.weights_h.len() != self.nodes_h.len() || self.weights_v.len() != self.nodes_v.len() {
            return bad("each axis needs as many weights as nodes");
        }
        if self.shot_sd.iter().any(|s| !(s.is_finite() && *s >= 0.0)) {
            return bad("`shot_sd` must be finite and >= 0 (m)");
        }
        Ok((parts, nh, nv))
    }

    /// P(exactly c hits), c = 0..=rounds, for every row: `out` (rows, rounds + 1).
    pub fn distribution(&self, out: &mut [f64]) -> Result<(), CoreError> {
        let (parts, nh, nv) = self.check()?;
        let k = self.rounds;
        if out.len() != self.rows * (k + 1) {
            return Err(CoreError::InvalidInput("hit statistics: `out` needs (rows, rounds + 1) values".into()));
        }
        out.par_chunks_mut(k + 1).enumerate().for_each(|(row, dist)| self.row(row, parts, nh, nv, dist));
        Ok(())
    }

    /// One row on the CPU's widest vectors (the sweeps over the v nodes pack), the same
    /// bits on each (no fused multiply-adds).
    fn row(&self, row: usize, parts: usize, nh: usize, nv: usize, out: &mut [f64]) {
        #[inline(always)]
        fn run(p: &HitProblem<'_>, row: usize, parts: usize, nh: usize, nv: usize, out: &mut [f64]) {
            p.row_on(row, parts, nh, nv, out)
        }
        let p = self;
        crate::on_widest_vectors!(run(p: &HitProblem<'_>, row: usize, parts: usize, nh: usize, nv: usize, out: &mut [f64]) -> ())
    }

    #[inline(always)]
    fn row_on(&self, row: usize, parts: usize, nh: usize, nv: usize, out: &mut [f64]) {
        let k = self.rounds;
        let means = &self.means[row * k * 2..(row + 1) * k * 2];
        let (sh, sv) = (self.shot_sd[2 * row], self.shot_sd[2 * row + 1]);
        let (zh, wh) = (&self.nodes_h[row * nh..(row + 1) * nh], &self.weights_h[row * nh..(row + 1) * nh]);
        let (zv, wv) = (&self.nodes_v[row * nv..(row + 1) * nv], &self.weights_v[row * nv..(row + 1) * nv]);
        // The per-axis factors: a[(node_h, shot, part)], and b[(shot, part, node_v)] with the
        // v nodes contiguous, so that for one h node every shot's probability, and the
        // counts' recursion, run over all v nodes at once (loops LLVM vectorises).
        let km = k * parts;
        let mut a = vec![0.0; nh * km];
        let mut b = vec![0.0; km * nv];
        let (h_axis, v_axis) = (Axis::of(self.rects, 0), Axis::of(self.rects, 2));
        let mut phis = vec![0.0; k * (h_axis.edges.len() * nh).max(v_axis.edges.len() * nv)];
        // Every shot's centres (shot, node): its mean plus each shift node.
        let centres = |z: &[f64], axis: usize| -> Vec<f64> {
            (0..k).flat_map(|s| z.iter().map(move |z| means[2 * s + axis] + z)).collect()
        };
        let (ch, cv) = (centres(zh, 0), centres(zv, 1));
        h_axis.factors(&ch, nh, sh, &mut phis, |m, s, i, f| a[i * km + s * parts + m] = f);
        v_axis.factors(&cv, nv, sv, &mut phis, |m, s, j, f| b[(s * parts + m) * nv + j] = f);
        out.iter_mut().for_each(|x| *x = 0.0);
        // d[(count, node_v)]: P(count hits so far) at each v node of this h node.
        let mut d = vec![0.0; (k + 1) * nv];
        let mut p = vec![0.0; nv];
        for i in 0..nh {
            // The v nodes this h node pairs with at a weight that matters; a pair this light
            // moves no probability by more than its weight (p <= 1). Pairs inside the span
            // that are lighter are solved but not added, as if skipped.
            let Some(lo) = (0..nv).find(|&j| wh[i] * wv[j] >= NEGLIGIBLE_WEIGHT) else { continue };
            let hi = (lo..nv).rev().find(|&j| wh[i] * wv[j] >= NEGLIGIBLE_WEIGHT).unwrap_or(lo) + 1;
            let span = hi - lo;
            let ai = &a[i * km..(i + 1) * km];
            let p = &mut p[..span];
            d.iter_mut().for_each(|x| *x = 0.0);
            d[lo..hi].iter_mut().for_each(|x| *x = 1.0);
            for s in 0..k {
                // p_s over the v nodes: sum_m a_m b_m, in the order of the parts.
                let b0 = &b[(s * parts) * nv + lo..(s * parts) * nv + hi];
                p.iter_mut().zip(b0).for_each(|(x, y)| *x = ai[s * parts] * y);
                for m in 1..parts {
                    let bm = &b[(s * parts + m) * nv + lo..(s * parts + m) * nv + hi];
                    let am = ai[s * parts + m];
                    p.iter_mut().zip(bm).for_each(|(x, y)| *x += am * y);
                }
                p.iter_mut().for_each(|x| *x = x.clamp(0.0, 1.0));
                // Add shot s: P(c) <- P(c) (1 - p) + P(c - 1) p, counts above s + 1 still 0.
                // (p = 0 leaves the counts exactly as they are: d (1 - 0) + d' 0 = d.)
                for c in (1..=s + 1).rev() {
                    let (below, here) = d.split_at_mut(c * nv);
                    let prev = &below[(c - 1) * nv + lo..(c - 1) * nv + hi];
                    here[lo..hi].iter_mut().zip(prev).zip(p.iter()).for_each(|((x, y), q)| {
                        *x = *x * (1.0 - q) + y * q;
                    });
                }
                d[lo..hi].iter_mut().zip(p.iter()).for_each(|(x, q)| *x *= 1.0 - q);
            }
            for j in lo..hi {
                let w = wh[i] * wv[j];
                if w < NEGLIGIBLE_WEIGHT {
                    continue;
                }
                for (c, o) in out.iter_mut().enumerate() {
                    *o += w * d[c * nv + j];
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// One burst with no shared shift: a single node of weight 1.
    fn one_node<'a>(means: &'a [f64], shot_sd: &'a [f64], rounds: usize) -> HitProblem<'a> {
        HitProblem {
            means,
            shot_sd,
            nodes_h: &[0.0],
            weights_h: &[1.0],
            nodes_v: &[0.0],
            weights_v: &[1.0],
            rects: &[-0.25, 0.25, -0.5, 0.5],
            rows: 1,
            rounds,
        }
    }

    /// No shared shift: the Poisson-binomial of the exact per-shot probabilities, written
    /// out for two shots.
    #[test]
    fn one_node_is_the_poisson_binomial() {
        let p = one_node(&[0.1, 0.0, 0.3, 0.4], &[0.2, 0.3], 2);
        let mut out = [0.0; 3];
        p.distribution(&mut out).unwrap();
        let q = |h: f64, v: f64| interval(-0.25 - h, 0.25 - h, 0.2) * interval(-0.5 - v, 0.5 - v, 0.3);
        let (p1, p2) = (q(0.1, 0.0), q(0.3, 0.4));
        let want = [(1.0 - p1) * (1.0 - p2), p1 * (1.0 - p2) + p2 * (1.0 - p1), p1 * p2];
        for (o, w) in out.iter().zip(want) {
            assert!((o - w).abs() < 1e-15, "{out:?} vs {want:?}");
        }
        // Phi from erfc against a known value: Phi(1) = 0.841344746068543.
        assert!((interval(f64::NEG_INFINITY, 1.0, 1.0) - 0.841_344_746_068_543).abs() < 1e-15);
    }

    /// Several parts, shots and nodes, some pairs negligible: the kernel's vectorised sweep
    /// over blocks of node pairs against the plain double sum over node pairs, written out
    /// (the same operations in the same order, so to the bit). Small rules (one block) and
    /// a large one (several blocks, h nodes wholly negligible at both ends).
    #[test]
    fn the_node_sweep_is_the_plain_sum_over_node_pairs() {
        let weights = |n: usize, far: f64| -> Vec<f64> {
            (0..n).map(|i| (-0.5 * ((i as f64 - 0.5 * (n - 1) as f64) * far).powi(2)).exp()).collect()
        };
        plain_sum_check(4, vec![1e-20, 0.2, 0.5, 0.3, 1e-3], vec![1e-19, 1e-3, 0.2, 0.4, 0.2, 0.1, 1e-18]);
        plain_sum_check(3, weights(61, 0.35), weights(9, 1.3));
    }

    fn plain_sum_check(rounds: usize, wh: Vec<f64>, wv: Vec<f64>) {
        let (nh, nv) = (wh.len(), wv.len());
        let means: Vec<f64> = (0..rounds * 2).map(|i| 0.05 * (i as f64) - 0.1).collect();
        let zh: Vec<f64> = (0..nh).map(|i| 0.5 * (i as f64 - 0.5 * (nh - 1) as f64) / nh as f64).collect();
        let zv: Vec<f64> = (0..nv).map(|j| 0.08 * (j as f64 - 0.5 * (nv - 1) as f64)).collect();
        let rects = [-0.2, 0.2, -0.8, -0.04, -0.25, 0.25, -0.04, 0.62, -0.11, 0.11, 0.62, 0.88];
        let p = HitProblem {
            means: &means,
            shot_sd: &[0.15, 0.2],
            nodes_h: &zh,
            weights_h: &wh,
            nodes_v: &zv,
            weights_v: &wv,
            rects: &rects,
            rows: 1,
            rounds,
        };
        let mut out = vec![0.0; rounds + 1];
        p.distribution(&mut out).unwrap();
        let mut want = vec![0.0; rounds + 1];
        for i in 0..nh {
            for j in 0..nv {
                let w = wh[i] * wv[j];
                if w < NEGLIGIBLE_WEIGHT {
                    continue;
                }
                let mut d = vec![0.0; rounds + 1];
                d[0] = 1.0;
                for s in 0..rounds {
                    let (ch, cv) = (means[2 * s] + zh[i], means[2 * s + 1] + zv[j]);
                    let mut q = 0.0;
                    for r in rects.chunks(4) {
                        q += interval(r[0] - ch, r[1] - ch, 0.15) * interval(r[2] - cv, r[3] - cv, 0.2);
                    }
                    let q: f64 = q.clamp(0.0, 1.0);
                    for c in (1..=s + 1).rev() {
                        d[c] = d[c] * (1.0 - q) + d[c - 1] * q;
                    }
                    d[0] *= 1.0 - q;
                }
                for c in 0..=rounds {
                    want[c] += w * d[c];
                }
            }
        }
        assert_eq!(out, want, "{nh} x {nv} nodes");
        assert!(
            (out.iter().sum::<f64>() - wh.iter().sum::<f64>() * wv.iter().sum::<f64>()).abs()
                < 1e-12 * out.iter().sum::<f64>()
        );
    }

    #[test]
    fn malformed_inputs_are_errors() {
        assert!(one_node(&[0.0; 3], &[0.1, 0.1], 2).distribution(&mut [0.0; 3]).is_err());
        assert!(one_node(&[0.0; 4], &[-0.1, 0.1], 2).distribution(&mut [0.0; 3]).is_err());
    }
}
