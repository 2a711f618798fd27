//! The spatial model (MODEL.md, "The spatial model"): the planar man-gun model plus
//! torso yaw psi about a vertical axis a lateral offset `e` to the left of the bore,
//! so each shot turns the body and the impacts form a two-dimensional group.
//! State y = (x, theta, psi, x_dot, theta_dot, psi_dot); the 3x3 mass matrix is
//! solved in closed form. With e = 0 the yaw decouples and (x, theta) follow the
//! planar model.

use nalgebra::{Matrix3, SVector, Vector3};

use crate::error::{non_negative, positive, CoreError};
use crate::fastmath::Elementary;
use crate::gravity::Gravity;
use crate::loads::{LaneLoads, Loads, StepEnds};
use crate::params::{Params, MAX_LENGTH, N_PARAMS, PARAM_NAMES};
use crate::rk::{Stats, Status, Step};
use crate::simd::F;
use crate::system::Model;

/// State size of the spatial model.
pub const N_SPATIAL: usize = 6;
/// The spatial state (m, rad, rad, m/s, rad/s, rad/s).
pub type SpatialState = SVector<f64, N_SPATIAL>;

/// The yaw fields added to the planar parameters, in this order.
pub const YAW_PARAM_NAMES: [&str; 5] = ["e", "IT", "K3", "C3", "psi0"];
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
}

impl Default for SpatialParams {
    /// MODEL.md's defaults (assumptions, to be replaced by calibration).
    fn default() -> Self {
        SpatialParams { planar: Params::default(), e: 0.05, it: 1.0, k3: 80.0, c3: 95.0, psi0: 0.0 }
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
        Ok(SpatialParams { planar, e: y[0], it: y[1], k3: y[2], c3: y[3], psi0: y[4] })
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

/// Indices into the coefficient array.
mod k {
    pub const MA: usize = 0;
    pub const MB: usize = 1;
    pub const IAB: usize = 2;
    pub const IT: usize = 3;
    pub const L0: usize = 4;
    pub const D0: usize = 5;
    pub const DELTA: usize = 6;
    pub const DELTA_P: usize = 7;
    pub const E: usize = 8;
    pub const K1: usize = 9;
    pub const K2: usize = 10;
    pub const K3: usize = 11;
    pub const C1: usize = 12;
    pub const C2: usize = 13;
    pub const C3: usize = 14;
    pub const X0: usize = 15;
    pub const THETA0: usize = 16;
    pub const PSI0: usize = 17;
    pub const G: usize = 18;
    pub const PX: usize = 19;
    pub const PTHETA: usize = 20;
    pub const COUNT: usize = 21;
}

/// The coefficients the right-hand side needs, generic over the number type like
/// the planar `Coeffs` (f64 for one trajectory, `F<L>` for L lanes).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpatialCoeffs<T = f64> {
    c: [T; k::COUNT],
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
        let mut c = [0.0; k::COUNT];
        c[k::MA] = q.ma;
        c[k::MB] = q.mb;
        c[k::IAB] = q.ia + q.ib;
        c[k::IT] = p.it;
        c[k::L0] = q.l0;
        c[k::D0] = q.delta0;
        c[k::DELTA] = q.delta;
        c[k::DELTA_P] = q.delta_p;
        c[k::E] = p.e;
        c[k::K1] = q.k1;
        c[k::K2] = q.k2;
        c[k::K3] = p.k3;
        c[k::C1] = q.c1;
        c[k::C2] = q.c2;
        c[k::C3] = p.c3;
        c[k::X0] = q.x0;
        c[k::THETA0] = q.theta0;
        c[k::PSI0] = p.psi0;
        c[k::G] = g;
        c[k::PX] = px;
        c[k::PTHETA] = ptheta;
        SpatialCoeffs { c }
    }

    /// M(q) at recoil x (m) and pitch theta (rad) (it does not depend on psi).
    pub fn mass_matrix(&self, x: f64, th: f64) -> Matrix3<f64> {
        let m = mass_terms(&self.c, x, th.sin(), th.cos());
        Matrix3::new(m[0], m[1], m[2], m[1], m[3], m[4], m[2], m[4], m[5])
    }
}

/// (m11, m12, m13, m22, m23, m33) of the symmetric mass matrix.
#[inline(always)]
fn mass_terms<T: Elementary>(c: &[T; k::COUNT], x: T, s: T, co: T) -> [T; 6] {
    let (ma, mb, e) = (c[k::MA], c[k::MB], c[k::E]);
    let (delta, l0, d0) = (c[k::DELTA], c[k::L0], c[k::D0]);
    // Reach (horizontal, along the aim) and height of A's and B's centroids in the pitch plane.
    let (rh_a, rz_a) = (x * co - delta * s, x * s + delta * co);
    let (rh_b, rz_b) = (l0 * co - d0 * s, l0 * s + d0 * co);
    let m11 = ma;
    let m12 = -(ma * delta);
    let m13 = ma * e * co;
    let m22 = c[k::IAB] + ma * (x * x + delta * delta) + mb * (l0 * l0 + d0 * d0);
    let m23 = -(e * (ma * rz_a + mb * rz_b));
    let m33 = c[k::IT] + c[k::IAB] * co * co + ma * (rh_a * rh_a + e * e) + mb * (rh_b * rh_b + e * e);
    [m11, m12, m13, m22, m23, m33]
}

impl<T: Elementary> SpatialCoeffs<T> {
    /// (x'', theta'', psi'') from M(q) q'' = f: Lagrange's equations of MODEL.md's T, V
    /// and P with the generalized gas forces (-F, F delta', -F e cos theta), the 3x3
    /// symmetric system solved by its adjugate (exact, branch-free).
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    pub fn accel(&self, force: T, x: T, th: T, ps: T, xd: T, thd: T, psd: T) -> (T, T, T) {
        let c = &self.c;
        let (s, co) = th.sin_cos();
        let two = T::splat(2.0);
        let (ma, mb, e) = (c[k::MA], c[k::MB], c[k::E]);
        let (delta, l0, d0) = (c[k::DELTA], c[k::L0], c[k::D0]);
        let (rh_a, rz_a) = (x * co - delta * s, x * s + delta * co);
        let (rh_b, rz_b) = (l0 * co - d0 * s, l0 * s + d0 * co);
        let [m11, m12, m13, m22, m23, m33] = mass_terms(c, x, s, co);
        // Velocity terms dT/dq - (dM/dt) q_dot: centrifugal and Coriolis.
        let cross = c[k::IAB] * s * co + ma * rh_a * rz_a + mb * rh_b * rz_b;
        let h0 = ma * (thd * thd * x + psd * psd * co * rh_a);
        let h1 = -(two * ma * x * xd * thd) - psd * psd * cross;
        let h2 = two * ma * e * s * xd * thd + e * thd * thd * (ma * rh_a + mb * rh_b) + two * psd * thd * cross
            - two * ma * psd * xd * co * rh_a;
        let g = c[k::G];
        let f0 = -force - c[k::C1] * xd - c[k::K1] * (x - c[k::X0]) - ma * g * s + c[k::PX] + h0;
        let f1 = force * c[k::DELTA_P] - c[k::C2] * thd - c[k::K2] * (th - c[k::THETA0]) - g * (mb * rh_b + ma * rh_a)
            + c[k::PTHETA]
            + h1;
        let f2 = -(force * e * co) - c[k::C3] * psd - c[k::K3] * (ps - c[k::PSI0]) + h2;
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

impl<const L: usize> SpatialCoeffs<F<L>> {
    fn zeros() -> Self {
        SpatialCoeffs { c: [F([0.0; L]); k::COUNT] }
    }

    fn set_lane(&mut self, l: usize, v: &SpatialCoeffs<f64>) {
        for i in 0..k::COUNT {
            self.c[i].0[l] = v.c[i];
        }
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
        let c = &self.coeffs.c;
        let (x, th, ps) = (y[0], y[1], y[2]);
        let (s, co) = th.sin_cos();
        0.5 * c[k::K2] * (th - c[k::THETA0]).powi(2)
            + 0.5 * c[k::K1] * (x - c[k::X0]).powi(2)
            + 0.5 * c[k::K3] * (ps - c[k::PSI0]).powi(2)
            + c[k::G] * (c[k::MB] * (c[k::L0] * s + c[k::D0] * co) + c[k::MA] * (x * s + c[k::DELTA] * co))
            - c[k::PX] * x
            - c[k::PTHETA] * th
    }

    /// Horizontal and vertical angles (rad) of a bullet leaving along the bore at
    /// state `y`, in the aim frame: tan gives the offsets per metre of range (h
    /// positive to the shooter's right, v positive up; MODEL.md "Impact point").
    pub fn shot_direction(&self, y: &SpatialState) -> (f64, f64) {
        let (th0, ps0) = (self.p.planar.theta0, self.p.psi0);
        let (sp, cp) = (y[2] - ps0).sin_cos();
        let (st, ct) = y[1].sin_cos();
        let d = [cp * ct, sp * ct, st];
        let (s0, c0) = th0.sin_cos();
        let (ax, ay, az) = (c0 * d[0] + s0 * d[2], d[1], -s0 * d[0] + c0 * d[2]);
        ((-ay / ax).atan(), (az / ax).atan())
    }
}

/// Running peaks of the spatial model: rearward recoil, muzzle rise, and the yaw
/// farthest from the aim (signed).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpatialPeaks {
    pub recoil: f64,
    pub pitch: f64,
    pub yaw: f64,
    /// The shoulder's loads (dampers C1, C2, C3).
    pub loads: Loads<3>,
}

/// What one spatial solve reports; on failure every physical output is NaN.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpatialSummary {
    /// theta(t_end) - theta0 (rad).
    pub theta_end: f64,
    /// psi(t_end) - psi0 (rad).
    pub psi_end: f64,
    pub y_end: [f64; N_SPATIAL],
    pub peak_recoil: f64,
    pub peak_pitch: f64,
    pub peak_yaw: f64,
    /// The shoulder's loads: peak force (N) and its time (s), impulse (N s), energy
    /// dissipated in C1, C2 and C3 (J).
    pub loads: Loads<3>,
    /// Elastic energy in K1, K2 and K3 at t_end (J).
    pub energy_stored: f64,
    pub stats: Stats,
    pub status: Status,
    pub t_reached: f64,
}

impl Default for SpatialSummary {
    fn default() -> Self {
        <Spatial as Model<N_SPATIAL>>::failed(Status::Success, 0.0, Stats::default())
    }
}

fn turns(v_old: f64, v_new: f64) -> bool {
    (v_old < 0.0 && v_new >= 0.0) || (v_old > 0.0 && v_new <= 0.0)
}

impl Model<N_SPATIAL> for Spatial {
    type Lanes<const L: usize> = SpatialCoeffs<F<L>>;
    type Tracker = SpatialPeaks;
    type Summary = SpatialSummary;
    const SHOT_VALUES: usize = 2;

    fn zero_lanes<const L: usize>() -> SpatialCoeffs<F<L>> {
        SpatialCoeffs::zeros()
    }

    fn set_lane<const L: usize>(&self, lanes: &mut SpatialCoeffs<F<L>>, l: usize) {
        lanes.set_lane(l, &self.coeffs);
    }

    #[inline(always)]
    fn rhs(&self, force: f64, y: &SpatialState) -> SpatialState {
        let (a, b, c) = self.coeffs.accel(force, y[0], y[1], y[2], y[3], y[4], y[5]);
        SpatialState::from([y[3], y[4], y[5], a, b, c])
    }

    #[inline(always)]
    fn rhs_lanes<const L: usize>(
        lanes: &SpatialCoeffs<F<L>>,
        force: F<L>,
        y: &[[f64; L]; N_SPATIAL],
    ) -> [[f64; L]; N_SPATIAL] {
        let (a, b, c) = lanes.accel(force, F(y[0]), F(y[1]), F(y[2]), F(y[3]), F(y[4]), F(y[5]));
        [y[3], y[4], y[5], a.0, b.0, c.0]
    }

    /// The shoulder force from (x, x_dot, x_ddot) = (y0, y3, f3); dampers C1, C2, C3 on
    /// the three rates.
    #[inline(always)]
    fn loads_lanes<const L: usize>(
        lanes: &SpatialCoeffs<F<L>>,
        h: &[f64; L],
        y: [&[[f64; L]; N_SPATIAL]; 2],
        f: [&[[f64; L]; N_SPATIAL]; 2],
    ) -> LaneLoads<L> {
        let c = &lanes.c;
        let mut out = LaneLoads::new(
            h,
            &c[k::K1].0,
            &c[k::C1].0,
            &c[k::X0].0,
            [&y[0][0], &y[1][0]],
            [&y[0][3], &y[1][3]],
            [&f[0][3], &f[1][3]],
        );
        for (i, damper) in [k::C1, k::C2, k::C3].into_iter().enumerate() {
            out.damper(i, h, &c[damper].0, [&y[0][3 + i], &y[1][3 + i]], [&f[0][3 + i], &f[1][3 + i]]);
        }
        out
    }

    fn initial_state(&self) -> SpatialState {
        let q = &self.p.planar;
        SpatialState::from([q.x0, q.theta0, self.p.psi0, 0.0, 0.0, 0.0])
    }

    /// (horizontal, vertical) angle of the bullet (rad).
    fn record_shot(&self, y: &SpatialState, out: &mut [f64]) {
        let (h, v) = self.shot_direction(y);
        out[0] = h;
        out[1] = v;
    }

    fn tracker(&self) -> SpatialPeaks {
        let q = &self.p.planar;
        SpatialPeaks { recoil: 0.0, pitch: 0.0, yaw: 0.0, loads: Loads::new(q.shoulder_force(q.x0, 0.0)) }
    }

    fn track(&self, peaks: &mut SpatialPeaks, ends: &StepEnds<'_, N_SPATIAL>) -> bool {
        let (y_old, y_new) = (ends.y_old, ends.y_new);
        let q = &self.p.planar;
        peaks.loads.add(ends.t_old, ends.t_new, ends.loads);
        peaks.recoil = peaks.recoil.max(q.x0 - y_new[0]);
        peaks.pitch = peaks.pitch.max(y_new[1] - q.theta0);
        let yaw = y_new[2] - self.p.psi0;
        if yaw.abs() > peaks.yaw.abs() {
            peaks.yaw = yaw;
        }
        (y_old[3] < 0.0 && y_new[3] >= 0.0) || (y_old[4] > 0.0 && y_new[4] <= 0.0) || turns(y_old[5], y_new[5])
    }

    fn track_dense(&self, peaks: &mut SpatialPeaks, step: &Step<'_, N_SPATIAL>) {
        let q = &self.p.planar;
        let (yo, yn) = (step.y_old, step.y_new);
        if yo[3] < 0.0 && yn[3] >= 0.0 {
            peaks.recoil = peaks.recoil.max(q.x0 - step.extremum(0, 3));
        }
        if yo[4] > 0.0 && yn[4] <= 0.0 {
            peaks.pitch = peaks.pitch.max(step.extremum(1, 4) - q.theta0);
        }
        if turns(yo[5], yn[5]) {
            let yaw = step.extremum(2, 5) - self.p.psi0;
            if yaw.abs() > peaks.yaw.abs() {
                peaks.yaw = yaw;
            }
        }
    }

    fn summary(&self, peaks: &SpatialPeaks, y_end: &SpatialState, stats: Stats, t_end: f64) -> SpatialSummary {
        let q = &self.p.planar;
        let stored = 0.5 * q.k1 * (y_end[0] - q.x0).powi(2)
            + 0.5 * q.k2 * (y_end[1] - q.theta0).powi(2)
            + 0.5 * self.p.k3 * (y_end[2] - self.p.psi0).powi(2);
        SpatialSummary {
            theta_end: y_end[1] - self.p.planar.theta0,
            psi_end: y_end[2] - self.p.psi0,
            y_end: std::array::from_fn(|i| y_end[i]),
            peak_recoil: peaks.recoil,
            peak_pitch: peaks.pitch,
            peak_yaw: peaks.yaw,
            loads: peaks.loads,
            energy_stored: stored,
            stats,
            status: Status::Success,
            t_reached: t_end,
        }
    }

    fn failed(status: Status, t: f64, stats: Stats) -> SpatialSummary {
        SpatialSummary {
            theta_end: f64::NAN,
            psi_end: f64::NAN,
            y_end: [f64::NAN; N_SPATIAL],
            peak_recoil: f64::NAN,
            peak_pitch: f64::NAN,
            peak_yaw: f64::NAN,
            loads: Loads::nan(),
            energy_stored: f64::NAN,
            stats,
            status,
            t_reached: t,
        }
    }
}
