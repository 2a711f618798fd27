//! The per-shot values at each muzzle exit: the bore's direction (the paper's shot
//! angle) and the bullet's launch direction (with the muzzle's own velocity: jump).

use nalgebra::SVector;

use crate::models::dynamics::Dynamics;

/// Angles per direction for a model with `dof` coordinates: the vertical one, and before
/// it the horizontal one where the model has yaw (`dof` > 2).
pub const fn angles_per_direction(dof: usize) -> usize {
    if dof > 2 {
        2
    } else {
        1
    }
}

/// Values recorded per shot: the bore's angles, then the launch's.
pub const fn shot_values(dof: usize) -> usize {
    2 * angles_per_direction(dof)
}

/// Where the shot value `k` sits among a shot's values: 0 the bore's vertical angle, 1
/// its horizontal one, 2 the launch's vertical angle, 3 its horizontal one.
pub const fn shot_value_index(dof: usize, k: usize) -> usize {
    let per = angles_per_direction(dof);
    let vertical = k % 2 == 0;
    (k / 2) * per + if vertical { per - 1 } else { 0 }
}

/// The shot values of model `m` at state `y` for muzzle velocity `v0` (m/s) into `out`
/// (len [`shot_values`]): bore (h, v), launch (h, v); without yaw bore v, launch v (rad).
#[inline(always)]
pub fn record_shot<M: Dynamics<N>, const N: usize>(m: &M, y: &SVector<f64, N>, v0: f64, out: &mut [f64]) {
    let (bh, bv) = m.bore_angles(y);
    let (lh, lv) = m.launch_angles(y, v0);
    if angles_per_direction(M::DOF) == 2 {
        out[..4].copy_from_slice(&[bh, bv, lh, lv]);
    } else {
        out[0] = bv;
        out[1] = lv;
    }
}
