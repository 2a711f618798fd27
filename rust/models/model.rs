//! The 2-DOF man-gun equations of motion, M(q) q'' = f(t, q, q') (docs/model.md).

use nalgebra::{Matrix2, SVector, Vector2};

use crate::error::CoreError;
use crate::fastmath::Elementary;
use crate::loads::{LaneLoads, Loads, StepEnds};
use crate::params::Params;
use crate::rk::{Stats, Status, Step};
use crate::simd::F;
use crate::system::Model;

/// State y = (x, theta, x_dot, theta_dot) in m, rad, m/s, rad/s.
pub type State = SVector<f64, N_STATE>;

/// The planar model's state size: (x, theta, x_dot, theta_dot).
pub const N_STATE: usize = 4;

/// How gravity enters: a choice of every model (its own module), named here too.
pub use crate::gravity::Gravity;

/// The parameter combinations the right-hand side needs, precomputed once.
/// Generic over the number type: `Coeffs<f64>` for one trajectory and
/// `Coeffs<F<L>>` for L SIMD lanes (one column per field).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Coeffs<T = f64> {
    pub ma: T,
    /// M_A delta (kg m): the off-diagonal of M.
    pub ma_delta: T,
    /// a22 without the x-dependent part: I_A + I_B + M_A delta^2 + M_B (L0^2 + delta0^2).
    pub a22_const: T,
    pub k1: T,
    pub k2: T,
    pub c1: T,
    pub c2: T,
    pub x0: T,
    pub theta0: T,
    pub delta_p: T,
    /// Gravity terms M_A g, M_B g L0, M_B g delta0, M_A g delta (N, N m).
    pub mag: T,
    pub mbg_l0: T,
    pub mbg_d0: T,
    pub mag_delta: T,
    /// Constant preload forces P_x (N) and P_theta (N m).
    pub px: T,
    pub ptheta: T,
}

impl<const L: usize> Coeffs<F<L>> {
    pub fn zeros() -> Self {
        let z = F([0.0; L]);
        Coeffs {
            ma: z,
            ma_delta: z,
            a22_const: z,
            k1: z,
            k2: z,
            c1: z,
            c2: z,
            x0: z,
            theta0: z,
            delta_p: z,
            mag: z,
            mbg_l0: z,
            mbg_d0: z,
            mag_delta: z,
            px: z,
            ptheta: z,
        }
    }

    /// Put one trajectory's coefficients into lane `l`.
    pub fn set_lane(&mut self, l: usize, c: &Coeffs<f64>) {
        self.ma.0[l] = c.ma;
        self.ma_delta.0[l] = c.ma_delta;
        self.a22_const.0[l] = c.a22_const;
        self.k1.0[l] = c.k1;
        self.k2.0[l] = c.k2;
        self.c1.0[l] = c.c1;
        self.c2.0[l] = c.c2;
        self.x0.0[l] = c.x0;
        self.theta0.0[l] = c.theta0;
        self.delta_p.0[l] = c.delta_p;
        self.mag.0[l] = c.mag;
        self.mbg_l0.0[l] = c.mbg_l0;
        self.mbg_d0.0[l] = c.mbg_d0;
        self.mag_delta.0[l] = c.mag_delta;
        self.px.0[l] = c.px;
        self.ptheta.0[l] = c.ptheta;
    }

    /// Lane `l` as scalar coefficients.
    pub fn lane(&self, l: usize) -> Coeffs<f64> {
        Coeffs {
            ma: self.ma.0[l],
            ma_delta: self.ma_delta.0[l],
            a22_const: self.a22_const.0[l],
            k1: self.k1.0[l],
            k2: self.k2.0[l],
            c1: self.c1.0[l],
            c2: self.c2.0[l],
            x0: self.x0.0[l],
            theta0: self.theta0.0[l],
            delta_p: self.delta_p.0[l],
            mag: self.mag.0[l],
            mbg_l0: self.mbg_l0.0[l],
            mbg_d0: self.mbg_d0.0[l],
            mag_delta: self.mag_delta.0[l],
            px: self.px.0[l],
            ptheta: self.ptheta.0[l],
        }
    }
}

impl<T: Elementary> Coeffs<T> {
    /// (x'', theta'') from M(q) q'' = f given sin(theta) and cos(theta): the 2x2 SPD
    /// system solved in closed form (Cramer's rule: exact, branch-free, no pivoting).
    /// The one kernel behind every right-hand side, single or SIMD lanes.
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    pub fn accel_sc(&self, force: T, x: T, th: T, xd: T, thd: T, s: T, c: T) -> (T, T) {
        let two = T::splat(2.0);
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
        let inv_det = T::splat(1.0) / (self.ma * a22 - self.ma_delta * self.ma_delta);
        ((a22 * f1 + self.ma_delta * f2) * inv_det, (self.ma_delta * f1 + self.ma * f2) * inv_det)
    }
}

impl<T: Elementary> Coeffs<T> {
    /// [`Coeffs::accel_sc`] with its own sin/cos: the right-hand side kernel.
    #[inline(always)]
    pub fn accel(&self, force: T, x: T, th: T, xd: T, thd: T) -> (T, T) {
        let (s, c) = th.sin_cos();
        self.accel_sc(force, x, th, xd, thd, s, c)
    }
}

/// The model: its parameters and the precomputed coefficients.
#[derive(Debug, Clone, Copy)]
pub struct ManGun {
    p: Params,
    g: f64,
    coeffs: Coeffs,
}

impl ManGun {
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
        };
        ManGun { p: *p, g, coeffs }
    }

    pub fn coeffs(&self) -> &Coeffs {
        &self.coeffs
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
        let c = &self.coeffs;
        let a22 = c.a22_const + c.ma * x * x;
        Matrix2::new(c.ma, -c.ma_delta, -c.ma_delta, a22)
    }

    /// dy/dt for gas force `force` (N).
    #[inline(always)]
    pub fn rhs(&self, force: f64, y: &State) -> State {
        let (xdd, thdd) = self.coeffs.accel(force, y[0], y[1], y[2], y[3]);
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
        0.5 * p.k2 * (th - p.theta0).powi(2)
            + 0.5 * p.k1 * (x - p.x0).powi(2)
            + p.mb * self.g * (p.l0 * s + p.delta0 * c)
            + p.ma * self.g * (x * s + p.delta * c)
            - self.coeffs.px * x
            - self.coeffs.ptheta * th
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

    /// The closed-form (Cramer) solve of the kernel against nalgebra's LU solve of
    /// M q'' = f, with f written out here from MODEL.md independently of the kernel.
    #[test]
    fn kernel_solve_matches_nalgebra_lu() {
        let p = Params { theta0: -0.07, ..Params::default() };
        let m = ManGun::new(&p, Gravity::Compensated).unwrap();
        let g = p.g;
        let (px, pt) = (
            p.ma * g * p.theta0.sin(),
            p.mb * g * (p.l0 * p.theta0.cos() - p.delta0 * p.theta0.sin())
                + p.ma * g * (p.x0 * p.theta0.cos() - p.delta * p.theta0.sin()),
        );
        for (i, force) in [0.0, 1500.0, 4000.0].iter().enumerate() {
            let y = State::new(0.18 + 0.01 * i as f64, 0.2 - 0.1 * i as f64, -1.1 + 0.4 * i as f64, 0.3);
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
            let d = m.rhs(*force, &y);
            assert!((d[2] - qdd[0]).abs() <= 1e-12 * qdd[0].abs().max(1.0), "{} vs {}", d[2], qdd[0]);
            assert!((d[3] - qdd[1]).abs() <= 1e-12 * qdd[1].abs().max(1.0), "{} vs {}", d[3], qdd[1]);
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

impl Default for ManGun {
    /// Table 1 with compensated gravity.
    fn default() -> Self {
        ManGun::from_valid(&Params::default(), Gravity::Compensated)
    }
}

/// Running peaks of the planar model: rearward recoil and muzzle rise; and the
/// shoulder's loads (dampers C1, C2).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Peaks {
    pub recoil: f64,
    pub pitch: f64,
    pub loads: Loads<2>,
}

impl Model<N_STATE> for ManGun {
    type Lanes<const L: usize> = Coeffs<F<L>>;
    type Tracker = Peaks;
    type Summary = Summary;
    const SHOT_VALUES: usize = 1;

    #[inline(always)]
    fn zero_lanes<const L: usize>() -> Coeffs<F<L>> {
        Coeffs::zeros()
    }

    #[inline(always)]
    fn set_lane<const L: usize>(&self, lanes: &mut Coeffs<F<L>>, l: usize) {
        lanes.set_lane(l, &self.coeffs);
    }

    #[inline(always)]
    fn rhs(&self, force: f64, y: &State) -> State {
        ManGun::rhs(self, force, y)
    }

    /// sin/cos in one branch-free pass over the lanes, then the kernel.
    #[inline(always)]
    fn rhs_lanes<const L: usize>(lanes: &Coeffs<F<L>>, force: F<L>, y: &[[f64; L]; N_STATE]) -> [[f64; L]; N_STATE] {
        let (xdd, thdd) = lanes.accel(force, F(y[0]), F(y[1]), F(y[2]), F(y[3]));
        [y[2], y[3], xdd.0, thdd.0]
    }

    /// The shoulder force from (x, x_dot, x_ddot) = (y0, y2, f2); dampers C1 on x_dot, C2 on theta_dot.
    #[inline(always)]
    fn loads_lanes<const L: usize>(
        c: &Coeffs<F<L>>,
        h: &[f64; L],
        y: [&[[f64; L]; N_STATE]; 2],
        f: [&[[f64; L]; N_STATE]; 2],
    ) -> LaneLoads<L> {
        let mut out = LaneLoads::new(
            h,
            &c.k1.0,
            &c.c1.0,
            &c.x0.0,
            [&y[0][0], &y[1][0]],
            [&y[0][2], &y[1][2]],
            [&f[0][2], &f[1][2]],
        );
        out.damper(0, h, &c.c1.0, [&y[0][2], &y[1][2]], [&f[0][2], &f[1][2]]);
        out.damper(1, h, &c.c2.0, [&y[0][3], &y[1][3]], [&f[0][3], &f[1][3]]);
        out
    }

    #[inline(always)]
    fn initial_state(&self) -> State {
        ManGun::initial_state(self)
    }

    /// The shot angle theta - theta0 (rad).
    #[inline(always)]
    fn record_shot(&self, y: &State, out: &mut [f64]) {
        out[0] = y[1] - self.p.theta0;
    }

    fn tracker(&self) -> Peaks {
        let y0 = self.initial_state();
        Peaks { recoil: 0.0, pitch: 0.0, loads: Loads::new(self.p.shoulder_force(y0[0], y0[2])) }
    }

    /// Peaks from the step's end; the dense output where the recoil velocity turns
    /// (largest rearward recoil) or the pitch rate does (largest rise) inside the step.
    /// The loads from the step's ends (see [`crate::loads`]).
    #[inline(always)]
    fn track(&self, peaks: &mut Peaks, ends: &StepEnds<'_, N_STATE>) -> bool {
        let (y_old, y_new) = (ends.y_old, ends.y_new);
        peaks.recoil = peaks.recoil.max(self.p.x0 - y_new[0]);
        peaks.pitch = peaks.pitch.max(y_new[1] - self.p.theta0);
        peaks.loads.add(ends.t_old, ends.t_new, ends.loads);
        recoil_turns(y_old, y_new) || pitch_turns(y_old, y_new)
    }

    fn track_dense(&self, peaks: &mut Peaks, step: &Step<'_, N_STATE>) {
        if recoil_turns(step.y_old, step.y_new) {
            peaks.recoil = peaks.recoil.max(self.p.x0 - step.extremum(0, 2));
        }
        if pitch_turns(step.y_old, step.y_new) {
            peaks.pitch = peaks.pitch.max(step.extremum(1, 3) - self.p.theta0);
        }
    }

    fn summary(&self, peaks: &Peaks, y_end: &State, stats: Stats, t_end: f64) -> Summary {
        let p = &self.p;
        Summary {
            theta_end: y_end[1] - self.p.theta0,
            y_end: std::array::from_fn(|i| y_end[i]),
            peak_recoil: peaks.recoil,
            peak_pitch: peaks.pitch,
            loads: peaks.loads,
            energy_stored: 0.5 * p.k1 * (y_end[0] - p.x0).powi(2) + 0.5 * p.k2 * (y_end[1] - p.theta0).powi(2),
            stats,
            status: Status::Success,
            t_reached: t_end,
        }
    }

    fn failed(status: Status, t: f64, stats: Stats) -> Summary {
        Summary::failed(status, t, stats)
    }
}

/// The recoil velocity turns from rearward to forward within the step.
#[inline(always)]
fn recoil_turns(y_old: &State, y_new: &State) -> bool {
    y_old[2] < 0.0 && y_new[2] >= 0.0
}

/// The pitch rate turns from rising to falling within the step.
#[inline(always)]
fn pitch_turns(y_old: &State, y_new: &State) -> bool {
    y_old[3] > 0.0 && y_new[3] <= 0.0
}

/// Scalar outputs of one trajectory. On failure every physical output is NaN.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Summary {
    /// theta(t_end) - theta0 (rad): the paper's objective.
    pub theta_end: f64,
    /// State at t_end (m, rad, m/s, rad/s).
    pub y_end: [f64; N_STATE],
    /// Largest rearward recoil max(X0 - x) (m).
    pub peak_recoil: f64,
    /// Largest muzzle rise max(theta - theta0) (rad).
    pub peak_pitch: f64,
    /// The shoulder's loads: peak force (N) and its time (s), impulse (N s), energy
    /// dissipated in C1 and C2 (J).
    pub loads: Loads<2>,
    /// Elastic energy in K1 and K2 at t_end (J).
    pub energy_stored: f64,
    pub stats: Stats,
    pub status: Status,
    /// Time reached (s): t_end on success, where the solver stopped otherwise.
    pub t_reached: f64,
}

impl Default for Summary {
    fn default() -> Self {
        Summary::failed(Status::Success, 0.0, Stats::default())
    }
}

impl Summary {
    pub(crate) fn failed(status: Status, t: f64, stats: Stats) -> Self {
        Summary {
            theta_end: f64::NAN,
            y_end: [f64::NAN; N_STATE],
            peak_recoil: f64::NAN,
            peak_pitch: f64::NAN,
            loads: Loads::nan(),
            energy_stored: f64::NAN,
            stats,
            status,
            t_reached: t,
        }
    }
}
