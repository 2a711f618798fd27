//! The model seam: what the integrator, the lane engine and the observers need of a
//! mechanical model, and nothing else. A model is pure dynamics (the way diffrax keeps
//! its vector field apart from what is saved): the right-hand side for one trajectory
//! and for L lanes side by side, the initial state, and the few constants the
//! observers read (the shoulder's springs and dampers, the bore's direction). What a
//! solve records (peaks, loads, the shot angles, the summary) is written once for every
//! model in [`crate::observe`]; step control knows no model at all ([`crate::method::rk`]).
//!
//! # Adding a model
//!
//! 1. Order the state as y = (q, q_dot) with the `DOF` generalized coordinates q in
//!    this order: recoil x (m), pitch theta (rad), then torso yaw psi (rad) if the model
//!    has it. The observers rely on it: the recoil peak is measured on q[0], the climb
//!    on q[1], the yaw on q[2], and the rates sit at `DOF + i`. N = 2 DOF.
//! 2. Write the coefficients the right-hand side needs with [`crate::lane_coeffs!`]: one
//!    struct generic over the number type, `f64` for one trajectory and `F<L>` for L
//!    lanes, so that [`Dynamics::rhs`] and [`Dynamics::rhs_lanes`] run one kernel and
//!    agree bit for bit (`tests/rust/core.rs` checks lanes against the scalar solver).
//! 3. [`Dynamics::initial_state`] is the rest (aim) state: q(0) are the coordinates the
//!    peaks and the shot angles are measured from, with q_dot(0) = 0.
//! 4. Give the shoulder spring and the dampers of every rate
//!    ([`Dynamics::stiffness`], [`Dynamics::damping`] and their lane forms), the bore's
//!    direction ([`Dynamics::bore_angles`]) and the bullet's launch direction
//!    ([`Dynamics::launch_angles`]). The right-hand side takes what drives it as a
//!    [`Drive`]: the gas (the axial force and a muzzle device's normal forces, applied at
//!    the muzzle) and the shooter's aim torques on pitch (q[1]) and yaw (q[2]), whose
//!    delayed law the model names with [`Dynamics::control`].
//! 5. A batch builds the model from a parameter row: implement
//!    [`crate::solve::batch::RowModel`] (its parameter names and validator live with the model).
//! 6. Name it once in the binding's model registry (`binding/convert.rs`, `ModelName` and
//!    `with_model!`) and give it a Python parameter class in `params.py`'s `MODELS`.
//!    Every output, analysis and plot then works for it.

use nalgebra::SVector;

use crate::method::fastmath::Elementary;
use crate::method::simd::F;
use crate::models::control::{Aim, AimControl};
use crate::models::device::Gas;

/// What drives a model at one time: the gas forces (N) and the shooter's aim torques
/// (N m, added to Q_theta and Q_psi).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Drive<T = f64> {
    pub gas: Gas<T>,
    pub aim: Aim<T>,
}

impl<T: Elementary> From<Gas<T>> for Drive<T> {
    /// The gas alone: a passive shooter (torques -0.0, which add exactly).
    #[inline(always)]
    fn from(gas: Gas<T>) -> Self {
        Drive { gas, aim: Aim { pitch: T::splat(-0.0), yaw: T::splat(-0.0) } }
    }
}

/// The most generalized coordinates a model has (recoil, pitch, yaw).
pub const MAX_DOF: usize = 3;

pub trait Dynamics<const N: usize>: Copy + Default + Send + Sync {
    /// The coefficients of L models side by side (structure of arrays).
    type Lanes<const L: usize>: Copy;
    /// Generalized coordinates: N = 2 DOF (rule 1).
    const DOF: usize;

    /// L lanes of zero coefficients (idle lanes compute harmlessly on them).
    fn zero_lanes<const L: usize>() -> Self::Lanes<L>;
    /// Put this model's coefficients into lane `l`.
    fn set_lane<const L: usize>(&self, lanes: &mut Self::Lanes<L>, l: usize);
    /// dy/dt under `drive`: the gas forces (N), the axial force along the bore and a
    /// muzzle device's normal forces at the muzzle, and the aim torques (N m). Must do
    /// exactly the arithmetic of [`Dynamics::rhs_lanes`] on one lane, so that lanes and
    /// the scalar integrator agree bit for bit.
    fn rhs(&self, drive: Drive, y: &SVector<f64, N>) -> SVector<f64, N>;
    /// dy/dt for every lane: `y[i][l]` is component i of lane l.
    fn rhs_lanes<const L: usize>(lanes: &Self::Lanes<L>, drive: Drive<F<L>>, y: &[[f64; L]; N]) -> [[f64; L]; N];
    /// The shooter's delayed aim control (passive unless a gain is set); a model without
    /// yaw leaves its yaw axis passive.
    fn control(&self) -> AimControl;
    /// y(0): the rest (aim) state (rule 3).
    fn initial_state(&self) -> SVector<f64, N>;
    /// The spring on each coordinate: K1 (N/m), K2 (N m/rad), K3 (N m/rad); 0 past `DOF`.
    fn stiffness(&self) -> [f64; MAX_DOF];
    /// The damper on each rate: C1 (N s/m), C2, C3 (N m s/rad); 0 past `DOF`.
    fn damping(&self) -> [f64; MAX_DOF];
    /// The shoulder spring per lane: (K1, C1, X0), for the shoulder force K1 (X0 - x) - C1 x_dot.
    fn shoulder_lanes<const L: usize>(lanes: &Self::Lanes<L>) -> [&[f64; L]; 3];
    /// The damper on rate `i < DOF` per lane.
    fn damping_lanes<const L: usize>(lanes: &Self::Lanes<L>, i: usize) -> &[f64; L];
    /// The bore's direction at state `y` in the aim frame: (horizontal, vertical) angles
    /// (rad), h positive to the shooter's right, v up. A model without yaw gives h = 0.
    fn bore_angles(&self, y: &SVector<f64, N>) -> (f64, f64);
    /// The bullet's launch direction at state `y` (angles as [`Dynamics::bore_angles`]):
    /// v_b = v0 d + dp_M/dt, the bore's direction at muzzle velocity `v0` (m/s) plus the
    /// muzzle point's velocity (MODEL.md "Launch: where the bullet really goes").
    fn launch_angles(&self, y: &SVector<f64, N>, v0: f64) -> (f64, f64);
}
