//! The 2-DOF man-gun equations of motion, M(q) q'' = f(t, q, q') (MODEL.md).

use nalgebra::{Matrix2, Vector2, Vector4};

use crate::error::CoreError;
use crate::params::Params;

/// State y = (x, theta, x_dot, theta_dot) in m, rad, m/s, rad/s.
pub type State = Vector4<f64>;

/// How gravity enters the model (MODEL.md, "Gravity modes").
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Gravity {
    /// Gravity acts, and a constant muscle preload makes rest at (X0, theta0) an equilibrium.
    Compensated,
    /// The paper's potential as printed: the weapon sags under gravity.
    Raw,
    /// g = 0 and no preload.
    Off,
}

impl Gravity {
    pub fn from_name(name: &str) -> Result<Self, CoreError> {
        match name {
            "compensated" => Ok(Gravity::Compensated),
            "raw" => Ok(Gravity::Raw),
            "off" => Ok(Gravity::Off),
            other => Err(CoreError::InvalidInput(format!(
                "`gravity` must be one of 'compensated', 'raw', 'off', got {other:?}"
            ))),
        }
    }
}

/// The model with its parameter combinations precomputed for the right-hand side.
#[derive(Debug, Clone, Copy)]
pub struct ManGun {
    p: Params,
    g: f64,
    /// Constant preload forces P_x (N) and P_theta (N m).
    preload: Vector2<f64>,
    /// a22 without the x-dependent part: I_A + I_B + M_A delta^2 + M_B (L0^2 + delta0^2).
    a22_const: f64,
    ma_delta: f64,
    /// Gravity moments: M_B g L0 + ..., split so one sin/cos pair serves the whole RHS.
    mbg_l0: f64,
    mbg_d0: f64,
    mag: f64,
    mag_delta: f64,
}

impl ManGun {
    pub fn new(p: &Params, gravity: Gravity) -> Result<Self, CoreError> {
        p.validate()?;
        let g = if gravity == Gravity::Off { 0.0 } else { p.g };
        let (s0, c0) = p.theta0.sin_cos();
        let preload = match gravity {
            Gravity::Compensated => Vector2::new(
                p.ma * g * s0,
                p.mb * g * (p.l0 * c0 - p.delta0 * s0) + p.ma * g * (p.x0 * c0 - p.delta * s0),
            ),
            Gravity::Raw | Gravity::Off => Vector2::zeros(),
        };
        Ok(ManGun {
            p: *p,
            g,
            preload,
            a22_const: p.ia
                + p.ib
                + p.ma * p.delta * p.delta
                + p.mb * (p.l0 * p.l0 + p.delta0 * p.delta0),
            ma_delta: p.ma * p.delta,
            mbg_l0: p.mb * g * p.l0,
            mbg_d0: p.mb * g * p.delta0,
            mag: p.ma * g,
            mag_delta: p.ma * g * p.delta,
        })
    }

    pub fn params(&self) -> &Params {
        &self.p
    }

    /// y(0) = (X0, theta0, 0, 0) in every gravity mode.
    pub fn initial_state(&self) -> State {
        State::new(self.p.x0, self.p.theta0, 0.0, 0.0)
    }

    /// The mass matrix M(q) at recoil coordinate `x` (m).
    #[inline(always)]
    pub fn mass_matrix(&self, x: f64) -> Matrix2<f64> {
        let a22 = self.a22_const + self.p.ma * x * x;
        Matrix2::new(self.p.ma, -self.ma_delta, -self.ma_delta, a22)
    }

    /// Generalized forces f(t, q, q') for gas force `force` (N) at state `y`.
    #[inline(always)]
    pub fn generalized_forces(&self, force: f64, y: &State) -> Vector2<f64> {
        let p = &self.p;
        let (x, th, xd, thd) = (y[0], y[1], y[2], y[3]);
        let (s, c) = th.sin_cos();
        let f1 = -force - p.c1 * xd + p.ma * x * thd * thd - p.k1 * (x - p.x0) - self.mag * s;
        let f2 = force * p.delta_p - p.c2 * thd - 2.0 * p.ma * x * xd * thd - p.k2 * (th - p.theta0)
            - self.mbg_l0 * c
            + self.mbg_d0 * s
            - self.mag * x * c
            + self.mag_delta * s;
        Vector2::new(f1, f2) + self.preload
    }

    /// dy/dt for gas force `force` (N). The 2x2 SPD solve is done in closed form
    /// (Cramer's rule on the nalgebra matrix): exact, branch-free, no pivoting needed.
    #[inline(always)]
    pub fn rhs(&self, force: f64, y: &State) -> State {
        let m = self.mass_matrix(y[0]);
        let f = self.generalized_forces(force, y);
        let inv_det = 1.0 / m.determinant();
        let xdd = (m[(1, 1)] * f[0] - m[(0, 1)] * f[1]) * inv_det;
        let thdd = (m[(0, 0)] * f[1] - m[(1, 0)] * f[0]) * inv_det;
        State::new(y[2], y[3], xdd, thdd)
    }

    /// Kinetic energy T (J).
    pub fn kinetic_energy(&self, y: &State) -> f64 {
        let qd = Vector2::new(y[2], y[3]);
        0.5 * qd.dot(&(self.mass_matrix(y[0]) * qd))
    }

    /// Potential V (J) including gravity and the preload's potential -P.q, so that
    /// T + V is conserved when C1 = C2 = 0 and F = 0 in every gravity mode.
    pub fn potential_energy(&self, y: &State) -> f64 {
        let p = &self.p;
        let (x, th) = (y[0], y[1]);
        let (s, c) = th.sin_cos();
        0.5 * p.k2 * (th - p.theta0).powi(2) + 0.5 * p.k1 * (x - p.x0).powi(2)
            + p.mb * self.g * (p.l0 * s + p.delta0 * c)
            + p.ma * self.g * (x * s + p.delta * c)
            - self.preload[0] * x
            - self.preload[1] * th
    }

    pub fn energy(&self, y: &State) -> f64 {
        self.kinetic_energy(y) + self.potential_energy(y)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Central-difference Lagrangian check: M q'' = f must equal
    /// d/dt dL/dq' - dL/dq + dP/dq' residual zero, computed from T and V numerically.
    #[test]
    fn equations_follow_from_energies() {
        let p = Params { theta0: 0.1, ..Params::default() };
        for gravity in [Gravity::Compensated, Gravity::Raw, Gravity::Off] {
            let m = ManGun::new(&p, gravity).unwrap();
            let y = State::new(0.19, 0.13, -0.7, 0.4);
            let force = 0.0;
            let acc = m.rhs(force, &y);
            // Generalized momentum p = dT/dq'; its time derivative along the motion via
            // finite differences of p(y + dt*ydot).
            let momentum = |y: &State| m.mass_matrix(y[0]) * Vector2::new(y[2], y[3]);
            let dt = 1e-6;
            let dp = (momentum(&(y + acc * dt)) - momentum(&(y - acc * dt))) / (2.0 * dt);
            let h = 1e-6;
            let mut dl_dq = Vector2::zeros();
            for i in 0..2 {
                let mut yp = y;
                let mut ym = y;
                yp[i] += h;
                ym[i] -= h;
                let lag = |z: &State| m.kinetic_energy(z) - m.potential_energy(z);
                dl_dq[i] = (lag(&yp) - lag(&ym)) / (2.0 * h);
            }
            let damping = Vector2::new(p.c1 * y[2], p.c2 * y[3]);
            let residual = dp - dl_dq + damping;
            assert!(residual.norm() < 1e-6, "{gravity:?}: residual {residual}");
        }
    }

    #[test]
    fn compensated_rest_is_equilibrium() {
        let p = Params { theta0: 0.2, ..Params::default() };
        let m = ManGun::new(&p, Gravity::Compensated).unwrap();
        let d = m.rhs(0.0, &m.initial_state());
        assert!(d.norm() < 1e-12, "{d}");
        let raw = ManGun::new(&p, Gravity::Raw).unwrap();
        assert!(raw.rhs(0.0, &raw.initial_state())[3] < -1.0);
    }
}
