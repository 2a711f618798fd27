//! What the shooter's body takes, gathered step by step in the engine: the force the
//! weapon puts on the shoulder, its peak and impulse, and the energy each damper
//! dissipates. Over each step a quantity is the cubic Hermite interpolant of its values
//! and rates at the two ends (the FSAL derivatives, so no extra evaluation): exact
//! integrals of the force and of the dissipated power C v^2 (the squared cubic), and
//! the cubic's maximum for the peak. The integrals are computed for all lanes at once
//! in the engine's vector part ([`LaneLoads`]); an accepted step adds its lane's share.

use nalgebra::SVector;

use crate::models::dynamics::{Dynamics, MAX_DOF};
use crate::models::params::shoulder_force;

/// Dampers a model may have (C1, C2, C3): one on each rate.
pub const MAX_DAMPERS: usize = MAX_DOF;

/// An accepted step: its times (s), the states at its ends and its load quantities.
#[derive(Debug, Clone, Copy)]
pub struct StepEnds<'a, const N: usize> {
    pub t_old: f64,
    pub t_new: f64,
    pub y_old: &'a SVector<f64, N>,
    pub y_new: &'a SVector<f64, N>,
    pub loads: &'a StepLoads,
}

/// One lane's load quantities over one step.
#[derive(Debug, Clone, Copy)]
pub struct StepLoads {
    /// The shoulder force (N) and its rate (N/s) at the step's ends.
    pub force: Ends,
    /// Its integral over the step (N s).
    pub impulse: f64,
    /// Energy dissipated by each damper over the step (J).
    pub dissipated: [f64; MAX_DAMPERS],
}

/// The load quantities of one step for L lanes side by side.
#[derive(Debug, Clone, Copy)]
pub struct LaneLoads<const L: usize> {
    force: [[f64; L]; 4],
    impulse: [f64; L],
    dissipated: [[f64; L]; MAX_DAMPERS],
}

/// The components of a lane quantity at a step's two ends: (x, x_dot, x_ddot) or (v, a).
pub type LaneEnds<'a, const L: usize> = [&'a [f64; L]; 2];

/// L lanes' columns of a state or derivative component: `cols[i][l]`.
type Cols<const L: usize, const N: usize> = [[f64; L]; N];

impl<const L: usize> LaneLoads<L> {
    /// The load quantities of a step of lengths `h` (s) for every lane of model `M`, from
    /// the states `y` and derivatives `f` at its two ends (`[old, new]`): the shoulder
    /// force from (x, x_dot, x_ddot) = (y0, y_DOF, f_DOF), and a damper on every rate.
    #[inline(always)]
    pub fn of<M: Dynamics<N>, const N: usize>(
        c: &M::Lanes<L>,
        h: &[f64; L],
        y: [&Cols<L, N>; 2],
        f: [&Cols<L, N>; 2],
    ) -> Self {
        let d = M::DOF;
        let [k1, c1, x0] = M::shoulder_lanes(c);
        let mut out = Self::new(h, k1, c1, x0, [&y[0][0], &y[1][0]], [&y[0][d], &y[1][d]], [&f[0][d], &f[1][d]]);
        for i in 0..d {
            let (v, a) = ([&y[0][d + i], &y[1][d + i]], [&f[0][d + i], &f[1][d + i]]);
            out.damper(i, h, M::damping_lanes(c, i), v, a);
        }
        out
    }

    /// The shoulder force K1 (X0 - x) - C1 x_dot over steps of lengths `h` (s), from
    /// the recoil coordinate x (m), its rate and its acceleration at both ends.
    #[inline(always)]
    pub fn new(
        h: &[f64; L],
        k1: &[f64; L],
        c1: &[f64; L],
        x0: &[f64; L],
        x: LaneEnds<L>,
        xd: LaneEnds<L>,
        xdd: LaneEnds<L>,
    ) -> Self {
        let mut out = LaneLoads { force: [[0.0; L]; 4], impulse: [0.0; L], dissipated: [[0.0; L]; MAX_DAMPERS] };
        for l in 0..L {
            let e = Ends {
                v0: shoulder_force(k1[l], c1[l], x0[l], x[0][l], xd[0][l]),
                d0: -(k1[l] * xd[0][l]) - c1[l] * xdd[0][l],
                v1: shoulder_force(k1[l], c1[l], x0[l], x[1][l], xd[1][l]),
                d1: -(k1[l] * xd[1][l]) - c1[l] * xdd[1][l],
            };
            out.force[0][l] = e.v0;
            out.force[1][l] = e.d0;
            out.force[2][l] = e.v1;
            out.force[3][l] = e.d1;
            out.impulse[l] = e.integral(h[l]);
        }
        out
    }

    /// Damper `i` of coefficient `c`, with velocity `v` and acceleration `a` at both ends.
    #[inline(always)]
    pub fn damper(&mut self, i: usize, h: &[f64; L], c: &[f64; L], v: LaneEnds<L>, a: LaneEnds<L>) {
        for l in 0..L {
            let e = Ends { v0: v[0][l], d0: a[0][l], v1: v[1][l], d1: a[1][l] };
            self.dissipated[i][l] = c[l] * e.integral_of_square(h[l]);
        }
    }

    /// Lane `l`'s share.
    #[inline(always)]
    pub fn lane(&self, l: usize) -> StepLoads {
        StepLoads {
            force: Ends { v0: self.force[0][l], d0: self.force[1][l], v1: self.force[2][l], d1: self.force[3][l] },
            impulse: self.impulse[l],
            dissipated: std::array::from_fn(|i| self.dissipated[i][l]),
        }
    }
}

/// A quantity at the two ends of a step: (value, rate) at the start and at the end.
#[derive(Debug, Clone, Copy)]
pub struct Ends {
    pub v0: f64,
    pub d0: f64,
    pub v1: f64,
    pub d1: f64,
}

impl Ends {
    /// The Hermite cubic a + b s + c s^2 + e s^3 in s = (t - t_old) / h.
    #[inline(always)]
    fn cubic(&self, h: f64) -> [f64; 4] {
        let (b0, b1) = (h * self.d0, h * self.d1);
        [self.v0, b0, 3.0 * (self.v1 - self.v0) - 2.0 * b0 - b1, 2.0 * (self.v0 - self.v1) + b0 + b1]
    }

    /// Integral over the step of length h.
    #[inline(always)]
    fn integral(&self, h: f64) -> f64 {
        0.5 * h * (self.v0 + self.v1) + h * h * (self.d0 - self.d1) / 12.0
    }

    /// Integral over the step of the square of the interpolant (exact: the integrals
    /// of s^k over [0, 1] are 1 / (k + 1)).
    #[inline(always)]
    fn integral_of_square(&self, h: f64) -> f64 {
        let [a, b, c, e] = self.cubic(h);
        h * (a * (a + b + (2.0 / 3.0) * c + 0.5 * e)
            + b * (b * (1.0 / 3.0) + 0.5 * c + 0.4 * e)
            + c * (0.2 * c + (1.0 / 3.0) * e)
            + e * e * (1.0 / 7.0))
    }

    /// The interpolant's largest value inside the step and where (fraction s in (0, 1)),
    /// if it has an interior maximum.
    #[inline(never)]
    pub fn interior_max(&self, h: f64) -> Option<(f64, f64)> {
        let [a, b, c, e] = self.cubic(h);
        // p'(s) = b + 2 c s + 3 e s^2; a maximum where p' falls through zero.
        let (qa, qb, qc) = (3.0 * e, 2.0 * c, b);
        let roots = if qa.abs() <= 1e-12 * (qb.abs() + qc.abs()) {
            [-qc / qb, f64::NAN]
        } else {
            let disc = qb * qb - 4.0 * qa * qc;
            if !(disc >= 0.0) {
                return None;
            }
            let r = disc.sqrt();
            [(-qb - r) / (2.0 * qa), (-qb + r) / (2.0 * qa)]
        };
        let mut best: Option<(f64, f64)> = None;
        for s in roots {
            // A maximum: p'' = 2 c + 6 e s < 0.
            if s > 0.0 && s < 1.0 && 2.0 * c + 6.0 * e * s < 0.0 {
                let p = a + s * (b + s * (c + s * e));
                if best.is_none_or(|(v, _)| p > v) {
                    best = Some((p, s));
                }
            }
        }
        best
    }
}

/// The running loads of one trajectory (dampers past the model's DOF stay 0).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Loads {
    /// Largest shoulder force (N) and its time (s).
    pub peak_force: f64,
    pub t_peak: f64,
    /// Integral of the shoulder force (N s).
    pub impulse: f64,
    /// Energy dissipated by each damper (J).
    pub dissipated: [f64; MAX_DAMPERS],
}

impl Loads {
    /// At t = 0 with shoulder force `f0` (N).
    pub fn new(f0: f64) -> Self {
        Loads { peak_force: f0, t_peak: 0.0, impulse: 0.0, dissipated: [0.0; MAX_DAMPERS] }
    }

    /// The loads of a failed solve.
    pub fn nan() -> Self {
        Loads { peak_force: f64::NAN, t_peak: f64::NAN, impulse: f64::NAN, dissipated: [f64::NAN; MAX_DAMPERS] }
    }

    /// Add one accepted step from `t_old` to `t_new` (s).
    #[inline(always)]
    pub fn add(&mut self, t_old: f64, t_new: f64, step: &StepLoads) {
        let (h, force) = (t_new - t_old, &step.force);
        self.impulse += step.impulse;
        for i in 0..MAX_DAMPERS {
            self.dissipated[i] += step.dissipated[i];
        }
        if force.v1 > self.peak_force {
            self.peak_force = force.v1;
            self.t_peak = t_new;
        }
        // A maximum inside the step where the force turns from rising to falling (the
        // step controller resolves the motion, so the force does not turn twice in a step).
        if force.d0 > 0.0 && force.d1 <= 0.0 {
            if let Some((p, s)) = force.interior_max(h) {
                if p > self.peak_force {
                    self.peak_force = p;
                    self.t_peak = t_old + s * h;
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hermite_rules_are_exact_for_cubics() {
        // p(t) = 1 + 2 t - 3 t^2 + 0.5 t^3 on [0, 2]: values and slopes at the ends.
        let p = |t: f64| 1.0 + 2.0 * t - 3.0 * t * t + 0.5 * t * t * t;
        let dp = |t: f64| 2.0 - 6.0 * t + 1.5 * t * t;
        let e = Ends { v0: p(0.0), d0: dp(0.0), v1: p(2.0), d1: dp(2.0) };
        let int = 2.0 + 4.0 - 8.0 + 2.0; // t + t^2 - t^3 + t^4/8 at 2
        assert!((e.integral(2.0) - int).abs() < 1e-14);
        // The square by a fine midpoint sum.
        let n = 200_000;
        let sq: f64 = (0..n).map(|i| p((i as f64 + 0.5) * 2.0 / n as f64).powi(2)).sum::<f64>() * 2.0 / n as f64;
        assert!((e.integral_of_square(2.0) - sq).abs() < 1e-9);
        // Its interior maximum: p' = 0 at t = 2 - sqrt(4 - 4/3) (the smaller root).
        let t_max = 2.0 - (4.0f64 - 4.0 / 3.0).sqrt();
        let (v, s) = e.interior_max(2.0).unwrap();
        assert!((2.0 * s - t_max).abs() < 1e-12 && (v - p(t_max)).abs() < 1e-12);
    }
}
