//! The spatial model (MODEL.md, "The spatial model"): the planar man-gun model plus
//! torso yaw psi about a vertical axis a lateral offset `e` to the left of the bore,
//! so each shot turns the body and the impacts form a two-dimensional group.
//! State y = (x, theta, psi, x_dot, theta_dot, psi_dot); the 3x3 mass matrix is
//! solved in closed form. With e = 0 the yaw decouples and (x, theta) follow the
//! planar model.

use nalgebra::{Matrix3, SVector, Vector3};

use crate::error::{non_negative, positive, CoreError};
use crate::method::fastmath::Elementary;
use crate::method::simd::F;
use crate::models::control::{AimControl, Axis};
use crate::models::dynamics::{Drive, Dynamics, MAX_DOF};
use crate::models::gravity::Gravity;
use crate::models::params::{Params, MAX_LENGTH, N_PARAMS, PARAM_NAMES};

/// State size of the spatial model.
pub const N_SPATIAL: usize = 6;
/// The spatial state (m, rad, rad, m/s, rad/s, rad/s).
pub type SpatialState = SVector<f64, N_SPATIAL>;

/// The yaw fields added to the planar parameters, in this order.
pub const YAW_PARAM_NAMES: [&str; 8] = ["e", "IT", "K3", "C3", "psi0", "Kp_psi", "Kd_psi", "Tmax_psi"];
/// Values in a spatial parameter row: the planar fields, then [`YAW_PARAM_NAMES`].
pub const N_SPATIAL_PARAMS: usize = N_PARAMS + YAW_PARAM_NAMES.len();

/// The spatial model's parameters: the planar ones and the torso yaw.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpatialParams {
    pub planar: Params,
    /// Lateral offset of the bore line to the right of the yaw axis e (m).
    pub e: f64,
    /// Yaw inertia of the torso IT (kg m^2).
    pub it: f64,
    /// Torso yaw stiffness K3 (N m/rad).
    pub k3: f64,
    /// Torso yaw damping C3 (N m s/rad).
    pub c3: f64,
    /// Aim yaw psi0 (rad).
    pub psi0: f64,
    /// The yaw axis of the delayed aim control: Kp_psi (N m/rad), Kd_psi (N m s/rad),
    /// Tmax_psi (N m).
    pub yaw_control: Axis,
}

impl Default for SpatialParams {
    /// MODEL.md's defaults (assumptions, to be replaced by calibration).
    fn default() -> Self {
        SpatialParams {
            planar: Params::default(),
            e: 0.05,
            it: 1.0,
            k3: 80.0,
            c3: 95.0,
            psi0: 0.0,
            yaw_control: Axis::default(),
        }
    }
}

impl SpatialParams {
    /// Build from a row of [`N_SPATIAL_PARAMS`] values (planar fields in
    /// `PARAM_NAMES` order, then [`YAW_PARAM_NAMES`]), validating every field.
    pub fn from_slice(row: &[f64]) -> Result<Self, CoreError> {
        let p = Self::from_slice_unchecked(row)?;
        p.validate()?;
        Ok(p)
    }

    /// Build from a row without the domain checks (only its length), for rows validated before.
    pub(crate) fn from_slice_unchecked(row: &[f64]) -> Result<Self, CoreError> {
        if row.len() != N_SPATIAL_PARAMS {
            return Err(CoreError::InvalidInput(format!(
                "a spatial parameter row needs {N_SPATIAL_PARAMS} values ({}, {}), got {}",
                PARAM_NAMES.join(", "),
                YAW_PARAM_NAMES.join(", "),
                row.len()
            )));
        }
        let planar = Params::from_slice_unchecked(&row[..N_PARAMS])?;
        let y = &row[N_PARAMS..];
        Ok(SpatialParams {
            planar,
            e: y[0],
            it: y[1],
            k3: y[2],
            c3: y[3],
            psi0: y[4],
            yaw_control: Axis { kp: y[5], kd: y[6], tmax: y[7] },
        })
    }

    /// The row of [`SpatialParams::from_slice`]: the planar fields, then the yaw ones.
    pub fn to_row(&self) -> Vec<f64> {
        let mut row = self.planar.to_array().to_vec();
        let y = &self.yaw_control;
        row.extend([self.e, self.it, self.k3, self.c3, self.psi0, y.kp, y.kd, y.tmax]);
        row
    }

    /// Domain checks: the planar ones, then the yaw fields and a positive definite
    /// 3x3 mass matrix at rest.
    pub fn validate(&self) -> Result<(), CoreError> {
        self.planar.validate()?;
        if !(self.e.abs() <= MAX_LENGTH) {
            return Err(CoreError::value("e", self.e, "finite with |value| <= 1000 m"));
        }
        positive("IT", self.it)?;
        non_negative("K3", self.k3)?;
        non_negative("C3", self.c3)?;
        if !(self.psi0.abs() <= std::f64::consts::FRAC_PI_2) {
            return Err(CoreError::value("psi0", self.psi0, "finite with |psi0| <= pi/2 rad"));
        }
        self.yaw_control.validate(["Kp_psi", "Kd_psi", "Tmax_psi"])?;
        let c = SpatialCoeffs::new(self, Gravity::Off);
        let m = c.mass_matrix(self.planar.x0, self.planar.theta0);
        let scale = m[(0, 0)] * m[(1, 1)] * m[(2, 2)];
        let det = m.determinant();
        if !(det.is_finite() && scale.is_finite() && det > 1e-12 * scale) {
            return Err(CoreError::InvalidInput(format!(
                "the spatial mass matrix is not positive definite at rest (det M = {det:e}); check e, IT and the planar geometry"
            )));
        }
        Ok(())
    }
}

crate::lane_coeffs! {
    /// The coefficients the right-hand side needs, like the planar `Coeffs`: masses (kg),
    /// inertias (kg m^2), lengths (m), springs and dampers, rest pose, g (m/s^2) and the
    /// gravity preloads P_x (N) and P_theta (N m).
    pub struct SpatialCoeffs {
        ma, mb, iab, it, l0, d0, delta, delta_p, e, k1, k2, k3, c1, c2, c3, x0, theta0, psi0, g, px, ptheta, lm,
    }
}

impl SpatialCoeffs<f64> {
    fn new(p: &SpatialParams, gravity: Gravity) -> Self {
        let q = &p.planar;
        let g = if gravity == Gravity::Off { 0.0 } else { q.g };
        let (s0, c0) = q.theta0.sin_cos();
        let (px, ptheta) = match gravity {
            // The preload cancels the generalized gravity force at the aim pose (no psi part).
            Gravity::Compensated => {
                (q.ma * g * s0, g * (q.mb * (q.l0 * c0 - q.delta0 * s0) + q.ma * (q.x0 * c0 - q.delta * s0)))
            }
            Gravity::Raw | Gravity::Off => (0.0, 0.0),
        };
        SpatialCoeffs {
            ma: q.ma,
            mb: q.mb,
            iab: q.ia + q.ib,
            it: p.it,
            l0: q.l0,
            d0: q.delta0,
            delta: q.delta,
            delta_p: q.delta_p,
            e: p.e,
            k1: q.k1,
            k2: q.k2,
            k3: p.k3,
            c1: q.c1,
            c2: q.c2,
            c3: p.c3,
            x0: q.x0,
            theta0: q.theta0,
            psi0: p.psi0,
            g,
            px,
            ptheta,
            lm: q.lm,
        }
    }

    /// M(q) at recoil x (m) and pitch theta (rad) (it does not depend on psi).
    pub fn mass_matrix(&self, x: f64, th: f64) -> Matrix3<f64> {
        let m = mass_terms(self, x, th.sin(), th.cos());
        Matrix3::new(m[0], m[1], m[2], m[1], m[3], m[4], m[2], m[4], m[5])
    }
}

/// (m11, m12, m13, m22, m23, m33) of the symmetric mass matrix.
#[inline(always)]
fn mass_terms<T: Elementary>(c: &SpatialCoeffs<T>, x: T, s: T, co: T) -> [T; 6] {
    let (ma, mb, e) = (c.ma, c.mb, c.e);
    let (delta, l0, d0) = (c.delta, c.l0, c.d0);
    // Reach (horizontal, along the aim) and height of A's and B's centroids in the pitch plane.
    let (rh_a, rz_a) = (x * co - delta * s, x * s + delta * co);
    let (rh_b, rz_b) = (l0 * co - d0 * s, l0 * s + d0 * co);
    let m11 = ma;
    let m12 = -(ma * delta);
    let m13 = ma * e * co;
    let m22 = c.iab + ma * (x * x + delta * delta) + mb * (l0 * l0 + d0 * d0);
    let m23 = -(e * (ma * rz_a + mb * rz_b));
    let m33 = c.it + c.iab * co * co + ma * (rh_a * rh_a + e * e) + mb * (rh_b * rh_b + e * e);
    [m11, m12, m13, m22, m23, m33]
}

impl<T: Elementary> SpatialCoeffs<T> {
    /// (x'', theta'', psi'') from M(q) q'' = f: Lagrange's equations of MODEL.md's T, V
    /// and P with the generalized gas forces (-F, F delta', -F e cos theta) of the axial
    /// force and those of a device's normal forces at the muzzle, the 3x3 symmetric
    /// system solved by its adjugate (exact, branch-free).
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    pub fn accel(&self, drive: Drive<T>, x: T, th: T, ps: T, xd: T, thd: T, psd: T) -> (T, T, T) {
        let Drive { gas, aim } = drive;
        let force = gas.axial;
        let c = self;
        let (s, co) = th.sin_cos();
        let two = T::splat(2.0);
        let (ma, mb, e) = (c.ma, c.mb, c.e);
        let (delta, l0, d0) = (c.delta, c.l0, c.d0);
        let (rh_a, rz_a) = (x * co - delta * s, x * s + delta * co);
        let (rh_b, rz_b) = (l0 * co - d0 * s, l0 * s + d0 * co);
        let [m11, m12, m13, m22, m23, m33] = mass_terms(c, x, s, co);
        // Velocity terms dT/dq - (dM/dt) q_dot: centrifugal and Coriolis.
        let cross = c.iab * s * co + ma * rh_a * rz_a + mb * rh_b * rz_b;
        let h0 = ma * (thd * thd * x + psd * psd * co * rh_a);
        let h1 = -(two * ma * x * xd * thd) - psd * psd * cross;
        let h2 = two * ma * e * s * xd * thd + e * thd * thd * (ma * rh_a + mb * rh_b) + two * psd * thd * cross
            - two * ma * psd * xd * co * rh_a;
        let g = c.g;
        let f0 = -force - c.c1 * xd - c.k1 * (x - c.x0) - ma * g * s + c.px + h0;
        let f1 = force * c.delta_p - c.c2 * thd - c.k2 * (th - c.theta0) - g * (mb * rh_b + ma * rh_a) + c.ptheta + h1;
        let f2 = -(force * e * co) - c.c3 * psd - c.k3 * (ps - c.psi0) + h2;
        // A device's ports at the muzzle p_M = p(x + Lm, delta'): vertical (Q_theta =
        // -kappa_v F u_M, Q_psi = kappa_v F e sin theta) and lateral (Q_psi = kappa_h F
        // (u_M cos theta - delta' sin theta)); lanes without a device skip them.
        let (f1, f2) = if gas.normal_v.any_nonzero() || gas.normal_h.any_nonzero() {
            let um = x + c.lm;
            (f1 - gas.normal_v * um, f2 + gas.normal_v * e * s + gas.normal_h * (um * co - c.delta_p * s))
        } else {
            (f1, f2)
        };
        // The shooter's aim torques (exact zeros -0.0 when passive; lanes skip them).
        let (f1, f2) =
            if aim.pitch.any_nonzero() || aim.yaw.any_nonzero() { (f1 + aim.pitch, f2 + aim.yaw) } else { (f1, f2) };
        let a = m22 * m33 - m23 * m23;
        let b = m13 * m23 - m12 * m33;
        let cc = m12 * m23 - m13 * m22;
        let d = m11 * m33 - m13 * m13;
        let ee = m12 * m13 - m11 * m23;
        let ff = m11 * m22 - m12 * m12;
        let inv_det = T::splat(1.0) / (m11 * a + m12 * b + m13 * cc);
        (
            (a * f0 + b * f1 + cc * f2) * inv_det,
            (b * f0 + d * f1 + ee * f2) * inv_det,
            (cc * f0 + ee * f1 + ff * f2) * inv_det,
        )
    }
}

/// The spatial model of one shooter.
#[derive(Debug, Clone, Copy)]
pub struct Spatial {
    p: SpatialParams,
    coeffs: SpatialCoeffs,
}

impl Default for Spatial {
    fn default() -> Self {
        Spatial::from_valid(&SpatialParams::default(), Gravity::Compensated)
    }
}

impl Spatial {
    pub fn new(p: &SpatialParams, gravity: Gravity) -> Result<Self, CoreError> {
        p.validate()?;
        Ok(Self::from_valid(p, gravity))
    }

    pub(crate) fn from_valid(p: &SpatialParams, gravity: Gravity) -> Self {
        Spatial { p: *p, coeffs: SpatialCoeffs::new(p, gravity) }
    }

    pub fn params(&self) -> &SpatialParams {
        &self.p
    }

    /// The g the model uses (m/s^2): 0 with gravity off.
    pub fn gravity_accel(&self) -> f64 {
        self.coeffs.g
    }

    pub fn mass_matrix(&self, y: &SpatialState) -> Matrix3<f64> {
        self.coeffs.mass_matrix(y[0], y[1])
    }

    /// Kinetic energy 1/2 q_dot^T M q_dot (J).
    pub fn kinetic_energy(&self, y: &SpatialState) -> f64 {
        let qd = Vector3::new(y[3], y[4], y[5]);
        0.5 * qd.dot(&(self.mass_matrix(y) * qd))
    }

    /// Potential (J): the planar potential with its preload, plus the yaw spring.
    pub fn potential_energy(&self, y: &SpatialState) -> f64 {
        let c = &self.coeffs;
        let (x, th, ps) = (y[0], y[1], y[2]);
        let (s, co) = th.sin_cos();
        0.5 * c.k2 * (th - c.theta0).powi(2)
            + 0.5 * c.k1 * (x - c.x0).powi(2)
            + 0.5 * c.k3 * (ps - c.psi0).powi(2)
            + c.g * (c.mb * (c.l0 * s + c.d0 * co) + c.ma * (x * s + c.delta * co))
            - c.px * x
            - c.ptheta * th
    }

    /// Horizontal and vertical angles (rad) of a bullet leaving along the bore at
    /// state `y`, in the aim frame: tan gives the offsets per metre of range (h
    /// positive to the shooter's right, v positive up; MODEL.md "Impact point").
    pub fn shot_direction(&self, y: &SpatialState) -> (f64, f64) {
        let (st, ct) = y[1].sin_cos();
        self.aim_angles(y[2], [ct, 0.0, st])
    }

    /// The launch direction's angles (rad) at state `y` for muzzle velocity `v0` (m/s):
    /// v_b = v0 d + dp_M/dt, with p_M = p(x + Lm, delta') (MODEL.md "Launch").
    pub fn launch_direction(&self, y: &SpatialState, v0: f64) -> (f64, f64) {
        let q = &self.p.planar;
        let (st, ct) = y[1].sin_cos();
        let (xd, thd, psd) = (y[3], y[4], y[5]);
        let (u, dp) = (y[0] + q.lm, q.delta_p);
        // In the torso's frame (before the yaw Rz(psi)): v0 d + x_dot d + theta_dot
        // dp_M/dtheta + psi_dot (e_Z x p_M), p_M's lateral coordinate being -e.
        let along = v0 + xd;
        let v = [
            along * ct + thd * (-u * st - dp * ct) + psd * self.p.e,
            psd * (u * ct - dp * st),
            along * st + thd * (u * ct - dp * st),
        ];
        self.aim_angles(y[2], v)
    }

    /// The (horizontal, vertical) angles (rad) in the aim frame of a direction `v` given
    /// in the torso's frame at yaw `psi` (rad): tan gives the offsets per metre of range.
    fn aim_angles(&self, psi: f64, v: [f64; 3]) -> (f64, f64) {
        let (th0, ps0) = (self.p.planar.theta0, self.p.psi0);
        let (sp, cp) = (psi - ps0).sin_cos();
        let d = [cp * v[0] - sp * v[1], sp * v[0] + cp * v[1], v[2]];
        let (s0, c0) = th0.sin_cos();
        let (ax, ay, az) = (c0 * d[0] + s0 * d[2], d[1], -s0 * d[0] + c0 * d[2]);
        ((-ay / ax).atan(), (az / ax).atan())
    }
}

impl Dynamics<N_SPATIAL> for Spatial {
    type Lanes<const L: usize> = SpatialCoeffs<F<L>>;
    const DOF: usize = 3;

    #[inline(always)]
    fn zero_lanes<const L: usize>() -> SpatialCoeffs<F<L>> {
        SpatialCoeffs::zeros()
    }

    #[inline(always)]
    fn set_lane<const L: usize>(&self, lanes: &mut SpatialCoeffs<F<L>>, l: usize) {
        lanes.set_lane(l, &self.coeffs);
    }

    #[inline(always)]
    fn rhs(&self, drive: Drive, y: &SpatialState) -> SpatialState {
        let (a, b, c) = self.coeffs.accel(drive, y[0], y[1], y[2], y[3], y[4], y[5]);
        SpatialState::from([y[3], y[4], y[5], a, b, c])
    }

    #[inline(always)]
    fn rhs_lanes<const L: usize>(
        lanes: &SpatialCoeffs<F<L>>,
        drive: Drive<F<L>>,
        y: &[[f64; L]; N_SPATIAL],
    ) -> [[f64; L]; N_SPATIAL] {
        let (a, b, c) = lanes.accel(drive, F(y[0]), F(y[1]), F(y[2]), F(y[3]), F(y[4]), F(y[5]));
        [y[3], y[4], y[5], a.0, b.0, c.0]
    }

    fn control(&self) -> AimControl {
        AimControl { tau_c: self.p.planar.tau_c, pitch: self.p.planar.pitch_control, yaw: self.p.yaw_control }
    }

    fn initial_state(&self) -> SpatialState {
        let q = &self.p.planar;
        SpatialState::from([q.x0, q.theta0, self.p.psi0, 0.0, 0.0, 0.0])
    }

    fn stiffness(&self) -> [f64; MAX_DOF] {
        [self.p.planar.k1, self.p.planar.k2, self.p.k3]
    }

    fn damping(&self) -> [f64; MAX_DOF] {
        [self.p.planar.c1, self.p.planar.c2, self.p.c3]
    }

    #[inline(always)]
    fn shoulder_lanes<const L: usize>(c: &SpatialCoeffs<F<L>>) -> [&[f64; L]; 3] {
        [&c.k1.0, &c.c1.0, &c.x0.0]
    }

    #[inline(always)]
    fn damping_lanes<const L: usize>(c: &SpatialCoeffs<F<L>>, i: usize) -> &[f64; L] {
        match i {
            0 => &c.c1.0,
            1 => &c.c2.0,
            _ => &c.c3.0,
        }
    }

    #[inline(always)]
    fn bore_angles(&self, y: &SpatialState) -> (f64, f64) {
        self.shot_direction(y)
    }

    fn launch_angles(&self, y: &SpatialState, v0: f64) -> (f64, f64) {
        self.launch_direction(y, v0)
    }
}
