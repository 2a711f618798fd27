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
//!
//! The rows of a batch run side by side, one per lane of a vector (8 on AVX-512, 4 else):
//! every loop is full width whatever the rule's size, and the lanes' arguments of Phi (the
//! same shot, edge and node of neighbouring shooters) mostly fall in one region of erfc,
//! the only one then computed ([`phi_coherent`]). Each lane does exactly the plain double
//! sum's operations for its row, so the bits do not depend on the lanes or the block.

use crate::error::CoreError;
use crate::impact::normal::{phi, phi_coherent};
use crate::method::simd::{Real, F};
use rayon::prelude::*;

/// The default [`HitProblem::min_pair_weight`]: only the outer Gauss-Hermite nodes'
/// products (under 1e-13 in all).
pub const NEGLIGIBLE_WEIGHT: f64 = 1e-16;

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
    /// Node pairs lighter than this are skipped (the tensor rule's corners). Their summed
    /// weight bounds the change in every P(k hits), each pair's being a probability: the
    /// caller chooses it and states that sum (`shoulderfire.metrics.hits`).
    pub min_pair_weight: f64,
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
pub(super) struct Axis {
    pub(super) edges: Vec<f64>,
    pub(super) at: Vec<(usize, usize)>,
}

impl Axis {
    pub(super) fn of(rects: &[f64], offset: usize) -> Self {
        let mut edges: Vec<f64> = Vec::new();
        let mut index = |e: f64| match edges.iter().position(|&x| x == e) {
            Some(i) => i,
            None => {
                edges.push(e);
                edges.len() - 1
            }
        };
        let at = rects.chunks(4).map(|r| (index(r[offset]), index(r[offset + 1]))).collect();
        Axis { edges, at }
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
        if !(0.0..=1.0).contains(&self.min_pair_weight) {
            return bad("`min_pair_weight` must be in [0, 1]");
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
        let dims = Dims { parts, nh, nv };
        let axes = [Axis::of(self.rects, 0), Axis::of(self.rects, 2)];
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx512f") {
            self.blocks::<8>(dims, &axes, out);
            return Ok(());
        }
        self.blocks::<4>(dims, &axes, out);
        Ok(())
    }

    /// Every row, L rows a block side by side in the lanes of one vector, blocks in
    /// parallel; each thread keeps its work arrays from block to block. `axes`: the target's
    /// h and v edges.
    fn blocks<const L: usize>(&self, dims: Dims, axes: &[Axis; 2], out: &mut [f64]) {
        let k = self.rounds;
        out.par_chunks_mut(L * (k + 1)).enumerate().for_each_init(Scratch::<L>::default, |scratch, (b, out)| {
            self.block::<L>(Block { first: b * L, dims, axes }, scratch, out)
        });
    }

    /// Rows first.. (as many as `out` holds, at most L) on the CPU's widest vectors, the
    /// same bits on each (no fused multiply-adds).
    fn block<const L: usize>(&self, at: Block<'_>, scratch: &mut Scratch<L>, out: &mut [f64]) {
        #[cfg(target_arch = "x86_64")]
        {
            #[target_feature(enable = "avx512f")]
            unsafe fn avx512<const L: usize>(p: &HitProblem<'_>, b: Block<'_>, s: &mut Scratch<L>, o: &mut [f64]) {
                p.block_on::<L>(b, s, o)
            }
            #[target_feature(enable = "avx2")]
            unsafe fn avx2<const L: usize>(p: &HitProblem<'_>, b: Block<'_>, s: &mut Scratch<L>, o: &mut [f64]) {
                p.block_on::<L>(b, s, o)
            }
            if L == 8 && std::arch::is_x86_feature_detected!("avx512f") {
                // SAFETY: the CPU supports AVX-512F, checked just above.
                return unsafe { avx512::<L>(self, at, scratch, out) };
            }
            if std::arch::is_x86_feature_detected!("avx2") {
                // SAFETY: the CPU supports AVX2, checked just above.
                return unsafe { avx2::<L>(self, at, scratch, out) };
            }
        }
        self.block_on::<L>(at, scratch, out)
    }

    /// One block: lane l is row first + l (the last row repeated past the end, its sums
    /// not written). Per lane, the same operations in the same order as the plain double
    /// sum over node pairs: for each pair (h node i, v node j) whose weight w matters,
    /// every shot's p = sum_m a_m b_m clamped to [0, 1], the Poisson-binomial recursion,
    /// then P(c) += w P(c | pair).
    #[inline(always)]
    fn block_on<const L: usize>(&self, at: Block<'_>, scratch: &mut Scratch<L>, out: &mut [f64]) {
        let (k, Block { first, dims, axes }) = (self.rounds, at);
        let Dims { parts, nh, nv } = dims;
        // (Plain loops fill the lanes: `array::from_fn` is not inlined into the vector context.)
        let mut rows = [0; L];
        for (l, r) in rows.iter_mut().enumerate() {
            *r = (first + l).min(self.rows - 1);
        }
        let km = k * parts;
        let zero = F([0.0; L]);
        scratch.a.resize(nh * km, zero);
        scratch.b.resize(nv * km, zero);
        self.axis_factors::<L>((0, &axes[0]), &rows, self.nodes_h, nh, &mut scratch.phis, &mut scratch.a);
        self.axis_factors::<L>((1, &axes[1]), &rows, self.nodes_v, nv, &mut scratch.phis, &mut scratch.b);
        let (d, sums) = (&mut scratch.d, &mut scratch.sums);
        // Bursts of up to 12 rounds with the counts in fixed arrays (the recursion's loops
        // unrolled, the counts in registers); longer ones in the thread's work arrays.
        macro_rules! sweep_fixed {
            ($($k:literal)*) => {
                match k {
                    $($k => {
                        let (mut d, mut sums) = ([zero; $k + 1], [zero; $k + 1]);
                        self.sweep::<L>(&rows, dims, $k, [&scratch.a, &scratch.b], &mut d, &mut sums);
                        write_lanes(&sums, out);
                    })*
                    _ => {
                        d.resize(k + 1, zero);
                        sums.resize(k + 1, zero);
                        self.sweep::<L>(&rows, dims, k, [&scratch.a, &scratch.b], d, sums);
                        write_lanes(sums, out);
                    }
                }
            };
        }
        sweep_fixed!(1 2 3 4 5 6 7 8 9 10 11 12);
    }

    /// The sum over node pairs (`ab`: the factors per axis) of the block's rows (lanes `rows`)
    /// into `sums` (k + 1 counts), `d` the counts of one pair.
    #[inline(always)]
    fn sweep<const L: usize>(
        &self,
        rows: &[usize; L],
        dims: Dims,
        k: usize,
        [a, b]: [&[F<L>]; 2],
        d: &mut [F<L>],
        sums: &mut [F<L>],
    ) {
        let Dims { parts, nh, nv } = dims;
        let km = k * parts;
        let weight = |w: &[f64], n: usize, i: usize| -> F<L> {
            let mut v = [0.0; L];
            for l in 0..L {
                v[l] = w[rows[l] * n + i];
            }
            F(v)
        };
        let (zero, one) = (F([0.0; L]), F([1.0; L]));
        sums.fill(zero);
        for i in 0..nh {
            let wh = weight(self.weights_h, nh, i);
            let ai = &a[i * km..(i + 1) * km];
            for j in 0..nv {
                let w = wh * weight(self.weights_v, nv, j);
                // A pair this light moves no probability by more than its weight (p <= 1).
                let mut keep = [0u64; L];
                let mut any = 0;
                for l in 0..L {
                    keep[l] = if w.0[l] < self.min_pair_weight { 0 } else { u64::MAX };
                    any |= keep[l];
                }
                if any == 0 {
                    continue;
                }
                let bj = &b[j * km..(j + 1) * km];
                d.fill(zero);
                d[0] = one;
                for s in 0..k {
                    let (a_s, b_s) = (&ai[s * parts..(s + 1) * parts], &bj[s * parts..(s + 1) * parts]);
                    let mut p = a_s[0] * b_s[0];
                    for (&am, &bm) in a_s[1..].iter().zip(&b_s[1..]) {
                        p = p + am * bm;
                    }
                    let (mut never, mut sure) = (true, true);
                    for x in p.0.iter_mut() {
                        *x = x.clamp(0.0, 1.0);
                        never &= *x == 0.0;
                        sure &= *x == 1.0;
                    }
                    // A shot that misses (or hits) in every lane leaves the counts as they are
                    // (shifts them up one): what the recursion below does then, to the bit.
                    if never {
                        continue;
                    }
                    if sure {
                        d.copy_within(0..s + 1, 1);
                        d[0] = zero;
                        continue;
                    }
                    let miss = one - p;
                    // Add shot s: P(c) <- P(c) (1 - p) + P(c - 1) p, counts above s + 1 still 0.
                    for c in (1..=s + 1).rev() {
                        d[c] = d[c] * miss + d[c - 1] * p;
                    }
                    d[0] = d[0] * miss;
                }
                for (sum, &dc) in sums.iter_mut().zip(d.iter()) {
                    *sum = F::select(keep, *sum + w * dc, *sum);
                }
            }
        }
    }

    /// Each part's factor along `axis` (0 = h, 1 = v) at every (node, shot) of the block's
    /// rows: P(lo - c <= X <= hi - c), c the shot's mean plus the node, X ~ N(0, sd^2)
    /// (sd = 0: the closed interval's indicator, as [`interval`]), into
    /// `out[(node k + shot) parts + part]`. Phi at each distinct edge of `edges` once per
    /// (node, shot), over the lanes at a time, into `phis`.
    #[inline(always)]
    fn axis_factors<const L: usize>(
        &self,
        (axis, edges): (usize, &Axis),
        rows: &[usize; L],
        nodes: &[f64],
        n: usize,
        phis: &mut Vec<F<L>>,
        out: &mut [F<L>],
    ) {
        let (k, parts) = (self.rounds, self.rects.len() / 4);
        let mut sd = [0.0; L];
        for l in 0..L {
            sd[l] = self.shot_sd[2 * rows[l] + axis];
        }
        let point = !sd.iter().all(|&s| s > 0.0);
        // A shot whose mean on this axis is an earlier shot's in every lane (each shot of a
        // planar burst has the same h) takes that shot's factors: the same operations.
        let mean = |s: usize, l: usize| self.means[(rows[l] * k + s) * 2 + axis];
        let same: Vec<Option<usize>> =
            (0..k).map(|s| (0..s).find(|&e| (0..L).all(|l| mean(e, l).to_bits() == mean(s, l).to_bits()))).collect();
        phis.resize(edges.edges.len(), F([0.0; L]));
        for i in 0..n {
            for s in 0..k {
                if let Some(e) = same[s] {
                    let (from, to) = ((i * k + e) * parts, (i * k + s) * parts);
                    out.copy_within(from..from + parts, to);
                    continue;
                }
                let mut c = [0.0; L];
                for l in 0..L {
                    c[l] = mean(s, l) + nodes[rows[l] * n + i];
                }
                for (ph, &e) in phis.iter_mut().zip(&edges.edges) {
                    *ph = phi_coherent((F([e; L]) - F(c)) / F(sd));
                }
                let at = (i * k + s) * parts;
                for (m, &(lo, hi)) in edges.at.iter().enumerate() {
                    out[at + m] = phis[hi] - phis[lo];
                }
                if point {
                    for (m, r) in self.rects.chunks(4).enumerate() {
                        for l in (0..L).filter(|&l| sd[l] <= 0.0) {
                            let (lo, hi) = (r[2 * axis] - c[l], r[2 * axis + 1] - c[l]);
                            out[at + m].0[l] = interval(lo, hi, sd[l]);
                        }
                    }
                }
            }
        }
    }
}

/// Each lane's counts into its row of `out` (rows of counts.len() values, one per lane
/// that holds a row).
#[inline(always)]
fn write_lanes<const L: usize>(counts: &[F<L>], out: &mut [f64]) {
    for (l, row) in out.chunks_mut(counts.len()).enumerate() {
        for (o, c) in row.iter_mut().zip(counts) {
            *o = c.0[l];
        }
    }
}

/// The sizes of a problem: target parts, and shift nodes per axis.
#[derive(Clone, Copy)]
struct Dims {
    parts: usize,
    nh: usize,
    nv: usize,
}

/// A block of rows: its first row, the problem's sizes and the target's h and v edges.
#[derive(Clone, Copy)]
struct Block<'a> {
    first: usize,
    dims: Dims,
    axes: &'a [Axis; 2],
}

/// One thread's work arrays, L lanes an element: the factors per axis, Phi at one
/// (node, shot)'s edges, the counts' recursion, and the sums over node pairs.
#[derive(Default)]
struct Scratch<const L: usize> {
    a: Vec<F<L>>,
    b: Vec<F<L>>,
    phis: Vec<F<L>>,
    d: Vec<F<L>>,
    sums: Vec<F<L>>,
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
            min_pair_weight: NEGLIGIBLE_WEIGHT,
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
    /// a large one (several blocks, h nodes wholly negligible at both ends), and a burst
    /// longer than the fixed-size counts.
    #[test]
    fn the_node_sweep_is_the_plain_sum_over_node_pairs() {
        let weights = |n: usize, far: f64| -> Vec<f64> {
            (0..n).map(|i| (-0.5 * ((i as f64 - 0.5 * (n - 1) as f64) * far).powi(2)).exp()).collect()
        };
        plain_sum_check(4, vec![1e-20, 0.2, 0.5, 0.3, 1e-3], vec![1e-19, 1e-3, 0.2, 0.4, 0.2, 0.1, 1e-18]);
        plain_sum_check(3, weights(61, 0.35), weights(9, 1.3));
        // Past the fixed-size counts (12 rounds): the work arrays' path.
        plain_sum_check(14, weights(7, 0.8), weights(6, 0.9));
        // Every shot a sure hit in every lane but one, a sure miss: the recursion's shortcuts.
        plain_sum_check_on(4, weights(5, 0.8), weights(6, 0.9), &[-1e3, 1e3, -1e3, 1e3], Some(2), NEGLIGIBLE_WEIGHT);
        // A cut that skips the rule's corner pairs (products under 0.02 of 1).
        let rects = [-0.2, 0.2, -0.8, -0.04, -0.25, 0.25, -0.04, 0.62, -0.11, 0.11, 0.62, 0.88];
        plain_sum_check_on(5, weights(9, 0.6), weights(8, 0.7), &rects, None, 0.02);
    }

    /// `ROWS` rows of different means (some with every shot at one h), sds (one row a point
    /// on each axis in turn), nodes and weights, solved in blocks of lanes, each against
    /// its own plain sum.
    fn plain_sum_check(rounds: usize, wh: Vec<f64>, wv: Vec<f64>) {
        let rects = [-0.2, 0.2, -0.8, -0.04, -0.25, 0.25, -0.04, 0.62, -0.11, 0.11, 0.62, 0.88];
        plain_sum_check_on(rounds, wh, wv, &rects, None, NEGLIGIBLE_WEIGHT);
    }

    /// [`plain_sum_check`] on `rects`, with shot `away` (if any) 10 km off in every row,
    /// node pairs lighter than `cut` skipped.
    fn plain_sum_check_on(rounds: usize, wh: Vec<f64>, wv: Vec<f64>, rects: &[f64], away: Option<usize>, cut: f64) {
        const ROWS: usize = 11;
        let (nh, nv) = (wh.len(), wv.len());
        // Rows from 8 on (a block of their own) and every third row before: each shot at
        // the same h (a planar burst), whose factors are shared.
        let means: Vec<f64> = (0..ROWS * rounds * 2)
            .map(|i| {
                let (row, at) = (i / (2 * rounds), i % (2 * rounds));
                let at = if at % 2 == 0 && (row >= 8 || row % 3 == 0) { 0 } else { at };
                0.05 * at as f64 - 0.1 + 0.013 * ((row * 2 * rounds + at) / 7) as f64
            })
            .collect();
        let mut means = means;
        if let Some(a) = away {
            (0..ROWS).for_each(|r| means[(r * rounds + a) * 2 + 1] += 1e4);
        }
        let sds: Vec<f64> = (0..ROWS)
            .flat_map(|r| [[0.15, 0.2], [0.0, 0.2], [0.15, 0.0]][r % 3].map(|s| s * (1.0 + 0.1 * r as f64)))
            .collect();
        let scale = |r: usize| 1.0 + 0.05 * r as f64;
        let zh: Vec<f64> = (0..ROWS * nh)
            .map(|i| scale(i / nh) * 0.5 * ((i % nh) as f64 - 0.5 * (nh - 1) as f64) / nh as f64)
            .collect();
        let zv: Vec<f64> =
            (0..ROWS * nv).map(|i| scale(i / nv) * 0.08 * ((i % nv) as f64 - 0.5 * (nv - 1) as f64)).collect();
        let (wh_rows, wv_rows): (Vec<f64>, Vec<f64>) = (
            (0..ROWS * nh).map(|i| wh[i % nh] * scale(i / nh)).collect(),
            (0..ROWS * nv).map(|i| wv[i % nv] / scale(i / nv)).collect(),
        );
        let p = HitProblem {
            means: &means,
            shot_sd: &sds,
            nodes_h: &zh,
            weights_h: &wh_rows,
            nodes_v: &zv,
            weights_v: &wv_rows,
            rects,
            min_pair_weight: cut,
            rows: ROWS,
            rounds,
        };
        let mut out = vec![0.0; ROWS * (rounds + 1)];
        p.distribution(&mut out).unwrap();
        // Both block widths (this CPU runs one of them), to the bit.
        let (parts, nh_, nv_) = p.check().unwrap();
        for out_l in [4, 8].map(|l| {
            let mut o = vec![0.0; ROWS * (rounds + 1)];
            let dims = Dims { parts, nh: nh_, nv: nv_ };
            let axes = [Axis::of(p.rects, 0), Axis::of(p.rects, 2)];
            if l == 4 {
                p.blocks::<4>(dims, &axes, &mut o)
            } else {
                p.blocks::<8>(dims, &axes, &mut o)
            }
            o
        }) {
            assert_eq!(out_l, out);
        }
        for row in 0..ROWS {
            let m = &means[row * rounds * 2..(row + 1) * rounds * 2];
            let (sh, sv) = (sds[2 * row], sds[2 * row + 1]);
            let (mut want, mut kept) = (vec![0.0; rounds + 1], 0.0);
            for i in 0..nh {
                for j in 0..nv {
                    let w = wh_rows[row * nh + i] * wv_rows[row * nv + j];
                    if w < p.min_pair_weight {
                        continue;
                    }
                    kept += w;
                    let mut d = vec![0.0; rounds + 1];
                    d[0] = 1.0;
                    for s in 0..rounds {
                        let (ch, cv) = (m[2 * s] + zh[row * nh + i], m[2 * s + 1] + zv[row * nv + j]);
                        let mut q = 0.0;
                        for r in rects.chunks(4) {
                            q += interval(r[0] - ch, r[1] - ch, sh) * interval(r[2] - cv, r[3] - cv, sv);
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
            let got = &out[row * (rounds + 1)..(row + 1) * (rounds + 1)];
            assert_eq!(got, &want[..], "row {row}, {nh} x {nv} nodes");
            // The counts of every pair kept sum to its weight.
            assert!((got.iter().sum::<f64>() - kept).abs() < 1e-12 * kept);
        }
    }

    #[test]
    fn malformed_inputs_are_errors() {
        assert!(one_node(&[0.0; 3], &[0.1, 0.1], 2).distribution(&mut [0.0; 3]).is_err());
        assert!(one_node(&[0.0; 4], &[-0.1, 0.1], 2).distribution(&mut [0.0; 3]).is_err());
        for cut in [-1e-3, 1.5, f64::NAN] {
            let p = HitProblem { min_pair_weight: cut, ..one_node(&[0.0; 4], &[0.1, 0.1], 2) };
            assert!(p.distribution(&mut [0.0; 3]).is_err(), "cut {cut}");
        }
    }
}
