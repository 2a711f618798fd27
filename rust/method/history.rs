//! The past of a delay differential equation with a constant delay tau, the way Hairer's
//! RETARD keeps it: the integrator's own dense output of every accepted step, for the
//! few components the delayed terms read, pruned to the last tau seconds. A step's
//! stages read y(t + c h - tau); with h <= tau (the caller caps h there) every such time
//! lies in steps already taken, so the method stays explicit.
//!
//! The bound: the history holds the accepted steps that end inside one delay window
//! [t - tau, t], plus the one that straddles its start; it never grows with t_end or
//! the number of shots, only with how finely the steps inside one delay are cut
//! ([`History::peak`] reports the most it held).

use std::collections::VecDeque;

use nalgebra::SVector;

use crate::tableau::Dense;

/// The most components a history keeps (pitch and yaw, each with its rate).
pub const MAX_COMPONENTS: usize = 4;
/// y_old and the dense output's coefficients (at most 7) of one component.
const SLOTS: usize = 8;

/// One accepted step's dense output, for the kept components.
#[derive(Debug, Clone, Copy)]
struct Piece {
    t_old: f64,
    t_new: f64,
    /// Per component: y_old, then the nested-Horner coefficients r_0..r_{n-1}.
    c: [[f64; SLOTS]; MAX_COMPONENTS],
}

/// The history of components `index` of the state: the state before t = 0 is `rest`.
#[derive(Debug, Clone)]
pub struct History {
    tau: f64,
    index: [usize; MAX_COMPONENTS],
    n_comp: usize,
    /// Coefficients per component of the pair's dense output (4 DOPRI5, 7 DOP853).
    n_coef: usize,
    rest: [f64; MAX_COMPONENTS],
    steps: VecDeque<Piece>,
    peak: usize,
}

impl Default for History {
    fn default() -> Self {
        History {
            tau: 0.0,
            index: [0; MAX_COMPONENTS],
            n_comp: 0,
            n_coef: 0,
            rest: [0.0; MAX_COMPONENTS],
            steps: VecDeque::new(),
            peak: 0,
        }
    }
}

impl History {
    /// Start a new trajectory (keeping the allocation): delay `tau` (s), the kept
    /// components `index` with their values `rest` before t = 0.
    pub fn reset(&mut self, tau: f64, index: &[usize], rest: &[f64]) {
        debug_assert!(index.len() <= MAX_COMPONENTS && index.len() == rest.len());
        self.tau = tau;
        self.n_comp = index.len();
        self.index[..index.len()].copy_from_slice(index);
        self.rest[..rest.len()].copy_from_slice(rest);
        self.n_coef = 0;
        self.steps.clear();
        self.peak = 0;
    }

    /// The most steps held at once since [`History::reset`].
    pub fn peak(&self) -> usize {
        self.peak
    }

    /// Keep the accepted step [t_old, t_new] from y_old with its dense output, and drop
    /// the steps that end before t_new - tau (no later stage reads them).
    pub fn push<const N: usize>(&mut self, t_old: f64, t_new: f64, y_old: &SVector<f64, N>, dense: &Dense<N>) {
        let mut piece = Piece { t_old, t_new, c: [[0.0; SLOTS]; MAX_COMPONENTS] };
        for (j, &i) in self.index[..self.n_comp].iter().enumerate() {
            piece.c[j][0] = y_old[i];
            for r in 0..dense.n {
                piece.c[j][1 + r] = dense.r[r][i];
            }
        }
        self.n_coef = dense.n;
        let oldest = t_new - self.tau;
        while self.steps.front().is_some_and(|p| p.t_new < oldest) {
            self.steps.pop_front();
        }
        self.steps.push_back(piece);
        self.peak = self.peak.max(self.steps.len());
    }

    /// The kept components at t - tau (t the time a stage is evaluated at, s): the rest
    /// values before 0, else the dense output of the step that holds t - tau (by
    /// bisection). Returns the components in `index` order.
    #[inline]
    pub fn delayed(&self, t: f64) -> [f64; MAX_COMPONENTS] {
        let td = t - self.tau;
        if td <= 0.0 || self.steps.is_empty() {
            return self.rest;
        }
        // The first step ending at or after td; past the newest (a rounding of t + h
        // against tau), the newest one.
        let i = self.steps.partition_point(|p| p.t_new < td).min(self.steps.len() - 1);
        let p = &self.steps[i];
        let s = (td - p.t_old) / (p.t_new - p.t_old);
        let s1 = 1.0 - s;
        let mut out = [0.0; MAX_COMPONENTS];
        for j in 0..self.n_comp {
            let c = &p.c[j];
            // Dense::eval's nested Horner form, one component.
            let mut acc = c[self.n_coef];
            for r in (0..self.n_coef - 1).rev() {
                acc = c[1 + r] + acc * if r % 2 == 0 { s1 } else { s };
            }
            out[j] = c[0] + acc * s;
        }
        out
    }
}
