//! The per-shot values: the bore's direction at each muzzle exit.

use nalgebra::SVector;

use crate::dynamics::Dynamics;

/// Values recorded per shot by a model with `dof` coordinates: the vertical angle, and
/// before it the horizontal one where the model has yaw (`dof` > 2).
pub const fn shot_values(dof: usize) -> usize {
    if dof > 2 {
        2
    } else {
        1
    }
}

/// The shot values of model `m` at state `y` into `out` (len [`shot_values`]):
/// (h, v) with yaw, v alone without (rad).
#[inline(always)]
pub fn record_shot<M: Dynamics<N>, const N: usize>(m: &M, y: &SVector<f64, N>, out: &mut [f64]) {
    let (h, v) = m.bore_angles(y);
    if shot_values(M::DOF) == 2 {
        out[0] = h;
        out[1] = v;
    } else {
        out[0] = v;
    }
}
