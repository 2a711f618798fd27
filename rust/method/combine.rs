//! The stage and solution sums of one attempted step, written once for both paths: one
//! trajectory's state (`SVector`, the scalar integrator) and L lanes' columns (`[[f64; L];
//! N]`, the lane engine). Each is `y + sum_j a_j h k_j` over the tableau's nonzero
//! coefficients, added in the same order with no fused multiply-add, so that a lane's bits
//! are the scalar trajectory's.

use nalgebra::SVector;

use crate::method::tableau::Tableau;

/// A state the sums run over.
pub trait Combine: Copy {
    /// The step size: one, or one per lane.
    type Step: Copy;
    /// `self += k * (coef * h)`, elementwise.
    fn add_scaled(&mut self, k: &Self, coef: f64, h: &Self::Step);
}

impl<const N: usize> Combine for SVector<f64, N> {
    type Step = f64;
    #[inline(always)]
    fn add_scaled(&mut self, k: &Self, coef: f64, h: &f64) {
        *self += *k * (coef * *h);
    }
}

impl<const L: usize, const N: usize> Combine for [[f64; L]; N] {
    type Step = [f64; L];
    #[inline(always)]
    fn add_scaled(&mut self, k: &Self, coef: f64, h: &[f64; L]) {
        for c in 0..N {
            for l in 0..L {
                self[c][l] += k[c][l] * (coef * h[l]);
            }
        }
    }
}

/// The input of stage `s`: `y + sum_{j < s} A[s][j] h k_j`.
#[inline(always)]
pub fn stage_input<T: Tableau, S: Combine>(y: &S, k: &[S], s: usize, h: &S::Step) -> S {
    let mut ys = *y;
    for j in 0..s {
        let a = T::A[s][j];
        if a != 0.0 {
            ys.add_scaled(&k[j], a, h);
        }
    }
    ys
}

/// The propagated solution `y + sum_j B[j] h k_j` over the stages before the last (the
/// last slot's input: the FSAL row of A).
#[inline(always)]
pub fn solution<T: Tableau, S: Combine>(y: &S, k: &[S], h: &S::Step) -> S {
    let mut y_new = *y;
    for j in 0..T::S - 1 {
        if T::B[j] != 0.0 {
            y_new.add_scaled(&k[j], T::B[j], h);
        }
    }
    y_new
}
