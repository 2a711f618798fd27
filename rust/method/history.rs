//! The past of a delay differential equation with a constant delay tau, the way Hairer's
//! RETARD keeps it: the integrator's own dense output of every accepted step, for the
//! few components the delayed terms read, pruned to the last tau seconds. A step's
//! stages read y(t + c h - tau); with h <= tau (the caller caps h there) every such time
//! lies in steps already taken, so the method stays explicit.
//!
//! The bound: the history holds the accepted steps that end inside one delay window
//! [t - tau, t], plus the one that straddles its start; it never grows with t_end or
//! the number of shots, only with how finely the steps inside one delay are cut
//! ([`History::peak`] reports the most it held). Each step takes 3 + components x
//! (coefficients + 1) doubles: 13 for DOPRI5 and one axis.

use std::cell::Cell;

use crate::method::tableau::Dense;

/// The most components a history keeps (pitch and yaw, each with its rate).
pub const MAX_COMPONENTS: usize = 4;
/// The most dense-output coefficients per component (DOP853's 7).
pub const MAX_COEFFS: usize = 7;

/// The history of components `index` of the state: the state before t = 0 is `rest`.
#[derive(Debug, Clone, Default)]
pub struct History {
    tau: f64,
    index: [usize; MAX_COMPONENTS],
    n_comp: usize,
    /// Coefficients per component of the pair's dense output (4 DOPRI5, 7 DOP853).
    n_coef: usize,
    rest: [f64; MAX_COMPONENTS],
    /// Per kept step (t_old, t_new, 1 / (t_new - t_old)), oldest first, from `head` on.
    times: Vec<[f64; 3]>,
    /// Per kept step and component: y_old, then the nested-Horner coefficients.
    coefs: Vec<f64>,
    /// Dropping the oldest steps moves `head`; the vectors are compacted once half of
    /// them is dropped (amortised O(1), one contiguous slice to search).
    head: usize,
    /// The step the last lookup found (an index into `times`): the stages of one step
    /// read the same one or the next, so most lookups need no search.
    hint: Cell<usize>,
    peak: usize,
}

impl History {
    /// Start a new trajectory (keeping the allocation): delay `tau` (s), the kept
    /// components `index` with their values `rest` before t = 0, dense outputs of
    /// `n_coef` coefficients per component.
    pub fn reset(&mut self, tau: f64, index: &[usize], rest: &[f64], n_coef: usize) {
        debug_assert!(index.len() <= MAX_COMPONENTS && index.len() == rest.len() && n_coef <= MAX_COEFFS);
        self.tau = tau;
        self.n_comp = index.len();
        self.index[..index.len()].copy_from_slice(index);
        self.rest[..rest.len()].copy_from_slice(rest);
        self.n_coef = n_coef;
        self.times.clear();
        self.coefs.clear();
        self.head = 0;
        self.hint.set(0);
        self.peak = 0;
    }

    /// The most steps held at once since [`History::reset`].
    pub fn peak(&self) -> usize {
        self.peak
    }

    fn stride(&self) -> usize {
        self.n_comp * (1 + self.n_coef)
    }

    /// Keep the accepted step [t_old, t_new]: `component(i, out)` writes state component
    /// i's y_old and its dense-output coefficients into `out` (1 + n_coef values). Drops
    /// the steps that end before t_new - tau (no later stage reads them).
    #[inline(always)]
    pub fn push_with(&mut self, t_old: f64, t_new: f64, mut component: impl FnMut(usize, &mut [f64])) {
        let oldest = t_new - self.tau;
        while self.head < self.times.len() && self.times[self.head][1] < oldest {
            self.head += 1;
        }
        let w = self.stride();
        if self.head > 16 && 2 * self.head > self.times.len() {
            self.times.drain(..self.head);
            self.coefs.drain(..self.head * w);
            self.hint.set(self.hint.get().saturating_sub(self.head));
            self.head = 0;
        }
        self.times.push([t_old, t_new, 1.0 / (t_new - t_old)]);
        let at = self.coefs.len();
        self.coefs.resize(at + w, 0.0);
        let per = 1 + self.n_coef;
        for (j, out) in self.coefs[at..].chunks_exact_mut(per).enumerate() {
            component(self.index[j], out);
        }
        self.peak = self.peak.max(self.times.len() - self.head);
    }

    /// [`History::push_with`] from a step's whole dense output and its y_old.
    pub fn push<const N: usize>(
        &mut self,
        t_old: f64,
        t_new: f64,
        y_old: &nalgebra::SVector<f64, N>,
        dense: &Dense<N>,
    ) {
        debug_assert_eq!(dense.n, self.n_coef);
        self.push_with(t_old, t_new, |i, out| {
            out[0] = y_old[i];
            for (r, o) in out[1..].iter_mut().enumerate() {
                *o = dense.r[r][i];
            }
        });
    }

    /// The index of the kept step holding td: the first that ends at or after it (the
    /// same answer whatever the hint, so every caller reads the same bits). The hinted
    /// step or its successor when it is that one, else by bisection.
    #[inline(always)]
    fn find(&self, td: f64) -> usize {
        let last = self.times.len() - 1;
        // Steps are contiguous (each starts where the last ended): step i is the first
        // ending at or after td iff t_old(i) < td <= t_new(i), or i is the oldest kept.
        let holds = |i: usize| {
            let [t_old, t_new, _] = self.times[i];
            td <= t_new && (td > t_old || i == self.head)
        };
        let h = self.hint.get().clamp(self.head, last);
        let i = if holds(h) {
            h
        } else if h < last && holds(h + 1) {
            h + 1
        } else {
            // Past the newest (a rounding of t + h against tau): the newest.
            (self.head + self.times[self.head..].partition_point(|p| p[1] < td)).min(last)
        };
        self.hint.set(i);
        i
    }

    /// The kept components at t - tau (t the time a stage is evaluated at, s): the rest
    /// values before 0, else the dense output of the step that holds t - tau. Returns the
    /// components in `index` order.
    #[inline(always)]
    pub fn delayed(&self, t: f64) -> [f64; MAX_COMPONENTS] {
        let td = t - self.tau;
        if td <= 0.0 || self.head == self.times.len() {
            return self.rest;
        }
        let i = self.find(td);
        let [t_old, _, inv_h] = self.times[i];
        let s = (td - t_old) * inv_h;
        let w = self.stride();
        let c = &self.coefs[i * w..(i + 1) * w];
        // The pairs' two layouts and one or two axes, each with its loops unrolled.
        match (self.n_coef, self.n_comp) {
            (4, 2) => eval::<4, 2>(c, s),
            (4, _) => eval::<4, 4>(c, s),
            (_, 2) => eval::<7, 2>(c, s),
            _ => eval::<7, 4>(c, s),
        }
    }
}

/// Dense::eval's nested Horner form with `R` coefficients, for the `C` components
/// stored in `c` (each y_old, then its R coefficients) at step fraction s.
#[inline(always)]
fn eval<const R: usize, const C: usize>(c: &[f64], s: f64) -> [f64; MAX_COMPONENTS] {
    let s1 = 1.0 - s;
    let mut out = [0.0; MAX_COMPONENTS];
    let c = &c[..C * (R + 1)];
    for j in 0..C {
        let c = &c[j * (R + 1)..(j + 1) * (R + 1)];
        let mut acc = c[R];
        for r in (0..R - 1).rev() {
            acc = c[1 + r] + acc * if r % 2 == 0 { s1 } else { s };
        }
        out[j] = c[0] + acc * s;
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A history of y = (t^2, 2t) in steps of uneven size (the dense output of a quadratic,
    /// exact in the nested form: y_old + s (ydiff + (1 - s) bspl)).
    fn quadratic(tau: f64) -> (History, Vec<f64>) {
        let mut h = History::default();
        h.reset(tau, &[0, 1], &[0.0, 0.0], 4);
        let mut knots = vec![0.0];
        let mut t: f64 = 0.0;
        for i in 0..400 {
            let step = 1e-3 * (1.0 + (i % 7) as f64);
            let (a, b) = (t, t + step);
            h.push_with(a, b, |i, out| {
                let (y0, y1, d0) = if i == 0 { (a * a, b * b, 2.0 * a) } else { (2.0 * a, 2.0 * b, 2.0) };
                let ydiff = y1 - y0;
                out.copy_from_slice(&[y0, ydiff, d0 * step - ydiff, 0.0, 0.0]);
            });
            t = b;
            knots.push(t);
        }
        (h, knots)
    }

    #[test]
    fn lookups_read_the_dense_output_one_delay_back_whatever_the_hint() {
        let tau = 0.05;
        let (h, knots) = quadratic(tau);
        let t_end = *knots.last().unwrap();
        // Times in the kept window, knots included, in two different orders.
        let mut times: Vec<f64> = knots.iter().copied().filter(|&k| k >= t_end - tau).map(|k| k + tau).collect();
        times.extend((0..200).map(|i| t_end - tau * i as f64 / 199.0 + tau * 0.999));
        let forward: Vec<_> = times.iter().map(|&t| h.delayed(t)).collect();
        let backward: Vec<_> = times.iter().rev().map(|&t| h.delayed(t)).collect();
        for (i, (f, b)) in forward.iter().zip(backward.iter().rev()).enumerate() {
            assert_eq!(f[0].to_bits(), b[0].to_bits(), "time {}", times[i]);
            let td = times[i] - tau;
            assert!((f[0] - td * td).abs() < 1e-15 && (f[1] - 2.0 * td).abs() < 1e-13, "{td}: {f:?}");
        }
        // The rest state before t = 0; one delay of steps kept, not the whole run.
        assert_eq!(h.delayed(0.5 * tau), [0.0; MAX_COMPONENTS]);
        assert!(h.peak() <= (tau / 1e-3) as usize + 2 && h.peak() < knots.len() / 4, "{}", h.peak());
    }
}
