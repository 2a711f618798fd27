//! The 2-DOF man-gun equations of motion, M(q) q'' = f(t, q, q') (docs/model.md).

use nalgebra::{Matrix2, SVector, Vector2};

use crate::error::CoreError;
use crate::method::fastmath::Elementary;
use crate::method::simd::F;
use crate::models::control::AimControl;
use crate::models::dynamics::{Drive, Dynamics, MAX_DOF};
use crate::models::gravity::Gravity;
use crate::models::params::Params;

/// PlanarState y = (x, theta, x_dot, theta_dot) in m, rad, m/s, rad/s.
pub type PlanarState = SVector<f64, N_PLANAR>;

/// The planar model's state size: (x, theta, x_dot, theta_dot).
pub const N_PLANAR: usize = 4;

crate::lane_coeffs! {
    /// The parameter combinations the right-hand side needs, precomputed once.
    pub struct Coeffs {
        ma,
        /// M_A delta (kg m): the off-diagonal of M.
        ma_delta,
        /// a22 without the x-dependent part: I_A + I_B + M_A delta^2 + M_B (L0^2 + delta0^2).
        a22_const,
        k1,
        k2,
        c1,
        c2,
        x0,
        theta0,
        delta_p,
        /// Gravity terms M_A g, M_B g L0, M_B g delta0, M_A g delta (N, N m).
        mag,
        mbg_l0,
        mbg_d0,
        mag_delta,
        /// Constant preload forces P_x (N) and P_theta (N m).
        px,
        ptheta,
        /// Centroid to muzzle Lm (m): the lever arm of the device's normal force is x + Lm.
        lm,
    }
}

impl<T: Elementary> Coeffs<T> {
    /// (x'', theta'') from M(q) q'' = f given sin(theta) and cos(theta): the 2x2 SPD
    /// system solved in closed form (Cramer's rule: exact, branch-free, no pivoting).
    /// The one kernel behind every right-hand side, single or SIMD lanes.
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    pub fn accel_sc(&self, drive: Drive<T>, x: T, th: T, xd: T, thd: T, s: T, c: T) -> (T, T) {
        let Drive { gas, aim } = drive;
        let two = T::splat(2.0);
        let force = gas.axial;
        let a22 = self.a22_const + self.ma * x * x;
        let f1 = -force - self.c1 * xd + self.ma * x * thd * thd - self.k1 * (x - self.x0) - self.mag * s + self.px;
        let f2 = force * self.delta_p
            - self.c2 * thd
            - two * self.ma * x * xd * thd
            - self.k2 * (th - self.theta0)
            - self.mbg_l0 * c
            + self.mbg_d0 * s
            - self.mag * x * c
            + self.mag_delta * s
            + self.ptheta;
        // A compensator's vertical ports: -kappa_v F_jet about the muzzle (x + Lm). Lanes
        // without one skip it (the planar model has no yaw, so lateral ports do nothing).
        let f2 = if gas.normal_v.any_nonzero() { f2 - gas.normal_v * (x + self.lm) } else { f2 };
        // The shooter's pitch torque (an exact zero -0.0 when passive; lanes skip it).
        let f2 = if aim.pitch.any_nonzero() { f2 + aim.pitch } else { f2 };
        let inv_det = T::splat(1.0) / (self.ma * a22 - self.ma_delta * self.ma_delta);
        ((a22 * f1 + self.ma_delta * f2) * inv_det, (self.ma_delta * f1 + self.ma * f2) * inv_det)
    }
}

impl<T: Elementary> Coeffs<T> {
    /// [`Coeffs::accel_sc`] with its own sin/cos: the right-hand side kernel.
    #[inline(always)]
    pub fn accel(&self, drive: Drive<T>, x: T, th: T, xd: T, thd: T) -> (T, T) {
        let (s, c) = th.sin_cos();
        self.accel_sc(drive, x, th, xd, thd, s, c)
    }
}

/// The model: its parameters and the precomputed coefficients.
#[derive(Debug, Clone, Copy)]
pub struct Planar {
    p: Params,
    g: f64,
    coeffs: Coeffs,
}

impl Planar {
    pub fn new(p: &Params, gravity: Gravity) -> Result<Self, CoreError> {
        p.validate()?;
        Ok(Self::from_valid(p, gravity))
    }

    /// The model of parameters already validated ([`Params::validate`]): for rows a
    /// batch checked once up front.
    pub(crate) fn from_valid(p: &Params, gravity: Gravity) -> Self {
        let g = if gravity == Gravity::Off { 0.0 } else { p.g };
        let (s0, c0) = p.theta0.sin_cos();
        let (px, ptheta) = match gravity {
            Gravity::Compensated => {
                (p.ma * g * s0, p.mb * g * (p.l0 * c0 - p.delta0 * s0) + p.ma * g * (p.x0 * c0 - p.delta * s0))
            }
            Gravity::Raw | Gravity::Off => (0.0, 0.0),
        };
        let coeffs = Coeffs {
            ma: p.ma,
            ma_delta: p.ma * p.delta,
            a22_const: p.ia + p.ib + p.ma * p.delta * p.delta + p.mb * (p.l0 * p.l0 + p.delta0 * p.delta0),
            k1: p.k1,
            k2: p.k2,
            c1: p.c1,
            c2: p.c2,
            x0: p.x0,
            theta0: p.theta0,
            delta_p: p.delta_p,
            mag: p.ma * g,
            mbg_l0: p.mb * g * p.l0,
            mbg_d0: p.mb * g * p.delta0,
            mag_delta: p.ma * g * p.delta,
            px,
            ptheta,
            lm: p.lm,
        };
        Planar { p: *p, g, coeffs }
    }

    pub fn coeffs(&self) -> &Coeffs {
        &self.coeffs
    }

    pub fn params(&self) -> &Params {
        &self.p
    }

    /// The g the model uses (m/s^2): 0 with gravity off.
    pub fn gravity_accel(&self) -> f64 {
        self.g
    }

    /// y(0) = (X0, theta0, 0, 0) in every gravity mode.
    pub fn initial_state(&self) -> PlanarState {
        PlanarState::new(self.p.x0, self.p.theta0, 0.0, 0.0)
    }

    /// The mass matrix M(q) at recoil coordinate `x` (m).
    #[inline(always)]
    pub fn mass_matrix(&self, x: f64) -> Matrix2<f64> {
        let c = &self.coeffs;
        let a22 = c.a22_const + c.ma * x * x;
        Matrix2::new(c.ma, -c.ma_delta, -c.ma_delta, a22)
    }

    /// dy/dt under `drive`: the gas forces (N) and the aim torques (N m).
    #[inline(always)]
    pub fn rhs(&self, drive: Drive, y: &PlanarState) -> PlanarState {
        let (xdd, thdd) = self.coeffs.accel(drive, y[0], y[1], y[2], y[3]);
        PlanarState::new(y[2], y[3], xdd, thdd)
    }

    /// Kinetic energy T (J).
    pub fn kinetic_energy(&self, y: &PlanarState) -> f64 {
        let qd = Vector2::new(y[2], y[3]);
        0.5 * qd.dot(&(self.mass_matrix(y[0]) * qd))
    }

    /// Potential V (J) including gravity and the preload's potential -P.q, so that
    /// T + V is conserved when C1 = C2 = 0 and F = 0 in every gravity mode.
    pub fn potential_energy(&self, y: &PlanarState) -> f64 {
        let p = &self.p;
        let (x, th) = (y[0], y[1]);
        let (s, c) = th.sin_cos();
        0.5 * p.k2 * (th - p.theta0).powi(2)
            + 0.5 * p.k1 * (x - p.x0).powi(2)
            + p.mb * self.g * (p.l0 * s + p.delta0 * c)
            + p.ma * self.g * (x * s + p.delta * c)
            - self.coeffs.px * x
            - self.coeffs.ptheta * th
    }

    pub fn energy(&self, y: &PlanarState) -> f64 {
        self.kinetic_energy(y) + self.potential_energy(y)
    }
}

impl Default for Planar {
    /// Table 1 with compensated gravity.
    fn default() -> Self {
        Planar::from_valid(&Params::default(), Gravity::Compensated)
    }
}

impl Dynamics<N_PLANAR> for Planar {
    type Lanes<const L: usize> = Coeffs<F<L>>;
    const DOF: usize = 2;

    #[inline(always)]
    fn zero_lanes<const L: usize>() -> Coeffs<F<L>> {
        Coeffs::zeros()
    }

    #[inline(always)]
    fn set_lane<const L: usize>(&self, lanes: &mut Coeffs<F<L>>, l: usize) {
        lanes.set_lane(l, &self.coeffs);
    }

    #[inline(always)]
    fn rhs(&self, drive: Drive, y: &PlanarState) -> PlanarState {
        Planar::rhs(self, drive, y)
    }

    /// sin/cos in one branch-free pass over the lanes, then the kernel.
    #[inline(always)]
    fn rhs_lanes<const L: usize>(
        lanes: &Coeffs<F<L>>,
        drive: Drive<F<L>>,
        y: &[[f64; L]; N_PLANAR],
    ) -> [[f64; L]; N_PLANAR] {
        let (xdd, thdd) = lanes.accel(drive, F(y[0]), F(y[1]), F(y[2]), F(y[3]));
        [y[2], y[3], xdd.0, thdd.0]
    }

    #[inline(always)]
    fn initial_state(&self) -> PlanarState {
        Planar::initial_state(self)
    }

    fn control(&self) -> AimControl {
        AimControl { tau_c: self.p.tau_c, pitch: self.p.pitch_control, ..AimControl::default() }
    }

    fn stiffness(&self) -> [f64; MAX_DOF] {
        [self.p.k1, self.p.k2, 0.0]
    }

    fn damping(&self) -> [f64; MAX_DOF] {
        [self.p.c1, self.p.c2, 0.0]
    }

    #[inline(always)]
    fn shoulder_lanes<const L: usize>(c: &Coeffs<F<L>>) -> [&[f64; L]; 3] {
        [&c.k1.0, &c.c1.0, &c.x0.0]
    }

    #[inline(always)]
    fn damping_lanes<const L: usize>(c: &Coeffs<F<L>>, i: usize) -> &[f64; L] {
        if i == 0 {
            &c.c1.0
        } else {
            &c.c2.0
        }
    }

    /// (0, theta - theta0): the planar bore stays in the vertical plane of the aim.
    #[inline(always)]
    fn bore_angles(&self, y: &PlanarState) -> (f64, f64) {
        (0.0, y[1] - self.p.theta0)
    }

    /// (0, theta - theta0 + jump): in the bore's frame the muzzle point moves at
    /// x_dot - delta' theta_dot along the bore and (x + Lm) theta_dot across it, so the
    /// bullet leaves at atan2((x + Lm) theta_dot, v0 + x_dot - delta' theta_dot) above it.
    fn launch_angles(&self, y: &PlanarState, v0: f64) -> (f64, f64) {
        let p = &self.p;
        let jump = ((y[0] + p.lm) * y[3]).atan2(v0 + y[2] - p.delta_p * y[3]);
        (0.0, y[1] - p.theta0 + jump)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::models::device::Gas;

    /// Central-difference Lagrangian check: M q'' = f must equal
    /// d/dt dL/dq' - dL/dq + dP/dq' residual zero, computed from T and V numerically.
    #[test]
    fn equations_follow_from_energies() {
        let p = Params { theta0: 0.1, ..Params::default() };
        for gravity in [Gravity::Compensated, Gravity::Raw, Gravity::Off] {
            let m = Planar::new(&p, gravity).unwrap();
            let y = PlanarState::new(0.19, 0.13, -0.7, 0.4);
            let force = 0.0;
            let acc = m.rhs(Gas::axial(force).into(), &y);
            // Generalized momentum p = dT/dq'; its time derivative along the motion via
            // finite differences of p(y + dt*ydot).
            let momentum = |y: &PlanarState| m.mass_matrix(y[0]) * Vector2::new(y[2], y[3]);
            let dt = 1e-6;
            let dp = (momentum(&(y + acc * dt)) - momentum(&(y - acc * dt))) / (2.0 * dt);
            let h = 1e-6;
            let mut dl_dq = Vector2::zeros();
            for i in 0..2 {
                let mut yp = y;
                let mut ym = y;
                yp[i] += h;
                ym[i] -= h;
                let lag = |z: &PlanarState| m.kinetic_energy(z) - m.potential_energy(z);
                dl_dq[i] = (lag(&yp) - lag(&ym)) / (2.0 * h);
            }
            let damping = Vector2::new(p.c1 * y[2], p.c2 * y[3]);
            let residual = dp - dl_dq + damping;
            assert!(residual.norm() < 1e-6, "{gravity:?}: residual {residual}");
        }
    }

    /// The closed-form (Cramer) solve of the kernel against nalgebra's LU solve of
    /// M q'' = f, with f written out here from MODEL.md independently of the kernel.
    #[test]
    fn kernel_solve_matches_nalgebra_lu() {
        let p = Params { theta0: -0.07, ..Params::default() };
        let m = Planar::new(&p, Gravity::Compensated).unwrap();
        let g = p.g;
        let (px, pt) = (
            p.ma * g * p.theta0.sin(),
            p.mb * g * (p.l0 * p.theta0.cos() - p.delta0 * p.theta0.sin())
                + p.ma * g * (p.x0 * p.theta0.cos() - p.delta * p.theta0.sin()),
        );
        for (i, force) in [0.0, 1500.0, 4000.0].iter().enumerate() {
            let y = PlanarState::new(0.18 + 0.01 * i as f64, 0.2 - 0.1 * i as f64, -1.1 + 0.4 * i as f64, 0.3);
            let (x, th, xd, thd) = (y[0], y[1], y[2], y[3]);
            let f = Vector2::new(
                -force - p.c1 * xd + p.ma * x * thd * thd - p.k1 * (x - p.x0) - p.ma * g * th.sin() + px,
                force * p.delta_p
                    - p.c2 * thd
                    - 2.0 * p.ma * x * xd * thd
                    - p.k2 * (th - p.theta0)
                    - p.mb * g * (p.l0 * th.cos() - p.delta0 * th.sin())
                    - p.ma * g * (x * th.cos() - p.delta * th.sin())
                    + pt,
            );
            let qdd = m.mass_matrix(x).lu().solve(&f).unwrap();
            let d = m.rhs(Gas::axial(*force).into(), &y);
            assert!((d[2] - qdd[0]).abs() <= 1e-12 * qdd[0].abs().max(1.0), "{} vs {}", d[2], qdd[0]);
            assert!((d[3] - qdd[1]).abs() <= 1e-12 * qdd[1].abs().max(1.0), "{} vs {}", d[3], qdd[1]);
        }
    }

    #[test]
    fn compensated_rest_is_equilibrium() {
        let p = Params { theta0: 0.2, ..Params::default() };
        let m = Planar::new(&p, Gravity::Compensated).unwrap();
        let d = m.rhs(Gas::axial(0.0).into(), &m.initial_state());
        assert!(d.norm() < 1e-12, "{d}");
        let raw = Planar::new(&p, Gravity::Raw).unwrap();
        assert!(raw.rhs(Gas::axial(0.0).into(), &raw.initial_state())[3] < -1.0);
    }
}
