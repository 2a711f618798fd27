//! The model seam: what the integrator and the lane engine need of a mechanical
//! model, and nothing more (the way diffrax separates terms from solvers). A model
//! has a state of `N` values; it gives its right-hand side for one trajectory and
//! for `L` lanes side by side, its initial state, what it records at each muzzle
//! exit, what it tracks along the way (peaks) and what a solve reports. The planar
//! man-gun model ([`crate::model::ManGun`], N = 4) is the first implementation; a
//! second model plugs in here without touching the integrator or the engine.

use nalgebra::SVector;

use crate::loads::{LaneLoads, StepEnds};
use crate::rk::{Stats, Status, Step};
use crate::simd::F;

pub trait Model<const N: usize>: Copy + Default + Send + Sync {
    /// The coefficients of L models side by side (structure of arrays).
    type Lanes<const L: usize>: Copy;
    /// What the model tracks along one trajectory (running peaks, say).
    type Tracker: Copy;
    /// What one solve reports.
    type Summary: Copy + Send;
    /// Values recorded per shot at its muzzle exit (the shot angle: 1).
    const SHOT_VALUES: usize;

    /// L lanes of zero coefficients (idle lanes compute harmlessly on them).
    fn zero_lanes<const L: usize>() -> Self::Lanes<L>;
    /// Put this model's coefficients into lane `l`.
    fn set_lane<const L: usize>(&self, lanes: &mut Self::Lanes<L>, l: usize);
    /// dy/dt under gas force `force` (N). Must do exactly the arithmetic of
    /// [`Model::rhs_lanes`] on one lane, so that lanes and the scalar integrator agree bit for bit.
    fn rhs(&self, force: f64, y: &SVector<f64, N>) -> SVector<f64, N>;
    /// dy/dt for every lane: `y[i][l]` is component i of lane l.
    fn rhs_lanes<const L: usize>(lanes: &Self::Lanes<L>, force: F<L>, y: &[[f64; L]; N]) -> [[f64; L]; N];
    /// The load quantities of a step of lengths `h` for every lane (see [`crate::loads`]),
    /// from the states `y` and derivatives `f` at its two ends (`[old, new]`).
    fn loads_lanes<const L: usize>(
        lanes: &Self::Lanes<L>,
        h: &[f64; L],
        y: [&[[f64; L]; N]; 2],
        f: [&[[f64; L]; N]; 2],
    ) -> LaneLoads<L>;
    /// y(0).
    fn initial_state(&self) -> SVector<f64, N>;
    /// The per-shot values at a muzzle exit with state `y`, into `out` (len SHOT_VALUES).
    fn record_shot(&self, y: &SVector<f64, N>, out: &mut [f64]);
    /// A fresh tracker at y(0).
    fn tracker(&self) -> Self::Tracker;
    /// Update the tracker from an accepted step's ends (states and derivatives); true if
    /// it also needs the step's dense output ([`Model::track_dense`]), which costs a
    /// gather of the stages.
    fn track(&self, tracker: &mut Self::Tracker, ends: &StepEnds<'_, N>) -> bool;
    /// Refine the tracker on the dense output of a step for which `track` asked it.
    fn track_dense(&self, tracker: &mut Self::Tracker, step: &Step<'_, N>);
    /// The report of a solve that reached `t_end` with state `y_end`.
    fn summary(&self, tracker: &Self::Tracker, y_end: &SVector<f64, N>, stats: Stats, t_end: f64) -> Self::Summary;
    /// The report of a solve that failed with `status` at time `t`.
    fn failed(status: Status, t: f64, stats: Stats) -> Self::Summary;
}
