//! The running peaks and loads of one trajectory, for every model: a peak is measured
//! on a coordinate from its rest value, the loads on the shoulder spring and the
//! dampers the model names ([`crate::models::dynamics::Dynamics`], rule 1).

use nalgebra::SVector;

use crate::method::rk::{Stats, Status, Step};
use crate::models::dynamics::{Dynamics, MAX_DOF};
use crate::models::params::shoulder_force;
use crate::observe::loads::{Loads, StepEnds};
use crate::observe::summary::Summary;

/// How a coordinate's peak is measured from its rest value q0.
#[derive(Debug, Clone, Copy)]
enum Peak {
    /// The largest fall max(q0 - q): the rearward recoil.
    Fall,
    /// The largest rise max(q - q0): the muzzle's climb.
    Rise,
    /// The signed value farthest from q0: the yaw, either way.
    Farthest,
}

/// The peak of each coordinate: recoil x, pitch theta, yaw psi.
const PEAKS: [Peak; MAX_DOF] = [Peak::Fall, Peak::Rise, Peak::Farthest];

impl Peak {
    #[inline(always)]
    fn update(self, best: &mut f64, q: f64, q0: f64) {
        match self {
            Peak::Fall => *best = best.max(q0 - q),
            Peak::Rise => *best = best.max(q - q0),
            Peak::Farthest => {
                let d = q - q0;
                if d.abs() > best.abs() {
                    *best = d;
                }
            }
        }
    }

    /// The coordinate turns inside a step whose rates at the ends are `old` and `new`:
    /// its peak may lie inside the step.
    #[inline(always)]
    fn turns(self, old: f64, new: f64) -> bool {
        let falling_stops = old < 0.0 && new >= 0.0;
        let rising_stops = old > 0.0 && new <= 0.0;
        match self {
            Peak::Fall => falling_stops,
            Peak::Rise => rising_stops,
            Peak::Farthest => falling_stops || rising_stops,
        }
    }
}

/// What one trajectory tracks: the rest coordinates, the peak of each coordinate and
/// the shoulder's loads.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tracker {
    rest: [f64; MAX_DOF],
    peaks: [f64; MAX_DOF],
    loads: Loads,
}

impl Tracker {
    /// A fresh tracker at y(0) of model `m`.
    pub fn new<M: Dynamics<N>, const N: usize>(m: &M) -> Self {
        let (y0, d) = (m.initial_state(), M::DOF);
        let rest = std::array::from_fn(|i| if i < d { y0[i] } else { 0.0 });
        let (k, c) = (m.stiffness(), m.damping());
        Tracker { rest, peaks: [0.0; MAX_DOF], loads: Loads::new(shoulder_force(k[0], c[0], y0[0], y0[0], y0[d])) }
    }

    /// Update from an accepted step's ends; true if a coordinate turns inside the step,
    /// so that its peak needs the step's dense output ([`Tracker::track_dense`]), which
    /// costs a gather of the stages.
    #[inline(always)]
    pub fn track<M: Dynamics<N>, const N: usize>(&mut self, ends: &StepEnds<'_, N>) -> bool {
        let d = M::DOF;
        self.loads.add(ends.t_old, ends.t_new, ends.loads);
        let mut dense = false;
        for i in 0..d {
            PEAKS[i].update(&mut self.peaks[i], ends.y_new[i], self.rest[i]);
            dense |= PEAKS[i].turns(ends.y_old[d + i], ends.y_new[d + i]);
        }
        dense
    }

    /// Refine the peaks on the dense output of a step for which `track` asked it: the
    /// extremum of each coordinate that turns inside the step.
    pub fn track_dense<M: Dynamics<N>, const N: usize>(&mut self, step: &Step<'_, N>) {
        self.refine(M::DOF, step.y_old.as_slice(), step.y_new.as_slice(), |i, di| step.extremum(i, di));
    }

    /// [`Tracker::track_dense`] on any step of a state whose first 2 `dof` components are a
    /// model's (q, q_dot), given the states at its ends and `extremum(i, di)`, the value of
    /// component i where its rate di turns inside the step (a state with more components,
    /// the operating group's, is tracked on the model's part).
    pub fn refine(&mut self, dof: usize, y_old: &[f64], y_new: &[f64], extremum: impl Fn(usize, usize) -> f64) {
        let d = dof;
        for i in 0..d {
            if PEAKS[i].turns(y_old[d + i], y_new[d + i]) {
                PEAKS[i].update(&mut self.peaks[i], extremum(i, d + i), self.rest[i]);
            }
        }
    }

    /// The summary of model `m`'s solve that reached `t_end` with state `y_end`.
    pub fn summary<M: Dynamics<N>, const N: usize>(
        &self,
        m: &M,
        y_end: &SVector<f64, N>,
        stats: Stats,
        t_end: f64,
    ) -> Summary {
        let (d, k, q0) = (M::DOF, m.stiffness(), &self.rest);
        let mut stored = 0.5 * k[0] * (y_end[0] - q0[0]).powi(2);
        for i in 1..d {
            stored += 0.5 * k[i] * (y_end[i] - q0[i]).powi(2);
        }
        let mut y = [0.0; 2 * MAX_DOF];
        y[..N].copy_from_slice(y_end.as_slice());
        Summary {
            theta_end: y_end[1] - q0[1],
            psi_end: if d > 2 { y_end[2] - q0[2] } else { 0.0 },
            y_end: y,
            peak_recoil: self.peaks[0],
            peak_pitch: self.peaks[1],
            peak_yaw: self.peaks[2],
            loads: self.loads,
            energy_stored: stored,
            stats,
            status: Status::Success,
            t_reached: t_end,
        }
    }
}
