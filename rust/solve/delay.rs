//! The delayed aim control of one trajectory, shared by the lane engine and the scalar
//! reference so that both do the same arithmetic: the control law
//! ([`crate::models::control`]) on the delayed state from the trajectory's own history
//! ([`crate::method::history`]), the step cap h <= tau_c, and the instability test.

use nalgebra::SVector;

use crate::method::history::History;
use crate::method::rk::{Options, Step};
use crate::models::control::{Aim, AimControl, UNSTABLE_AIM_ERROR};
use crate::models::dynamics::Dynamics;
use crate::solve::walk::SegmentWalk;

/// One trajectory's controller and its past (the allocation is kept across rows).
#[derive(Debug, Clone, Default)]
pub struct Delayed {
    /// None: a passive shooter (no history kept, no torques).
    control: Option<AimControl>,
    /// The aim pose (theta0, psi0) (rad) the deviations are measured from.
    aim: [f64; 2],
    /// Index of psi in the state, for models with yaw.
    yaw: Option<usize>,
    history: History,
}

impl Delayed {
    /// Start a trajectory of `model`, integrated by a pair whose dense output has
    /// `n_coef` coefficients per component: active if its control has any gain.
    pub fn start<M: Dynamics<N>, const N: usize>(&mut self, model: &M, n_coef: usize) {
        let control = model.control();
        let y0 = model.initial_state();
        let dof = M::DOF;
        let yaw = (dof > 2).then_some(2);
        self.aim = [y0[1], yaw.map_or(0.0, |i| y0[i])];
        self.yaw = yaw;
        if !control.is_active() {
            self.control = None;
            return;
        }
        self.control = Some(control);
        // Kept: theta and its rate, and psi and its rate when the yaw axis acts.
        if yaw.is_some() && control.yaw.is_active() {
            let rest = [self.aim[0], 0.0, self.aim[1], 0.0];
            self.history.reset(control.tau_c, &[1, dof + 1, 2, dof + 2], &rest, n_coef);
        } else {
            self.history.reset(control.tau_c, &[1, dof + 1], &[self.aim[0], 0.0], n_coef);
        }
    }

    /// Stop (the lane goes idle): passive until the next start.
    pub fn stop(&mut self) {
        self.control = None;
    }

    pub fn is_active(&self) -> bool {
        self.control.is_some()
    }

    /// The segment walk of this trajectory: the burst's breakpoints, and under active
    /// control those shifted by tau_c too.
    pub fn walk(&self) -> SegmentWalk {
        SegmentWalk::new(self.control.map(|c| c.tau_c))
    }

    /// The options of this trajectory: the steps capped at tau_c when the control acts,
    /// so every delayed time a stage reads lies in steps already taken.
    pub fn options(&self, opts: &Options) -> Options {
        match self.control {
            Some(c) => Options { h_max: opts.h_max.min(c.tau_c), ..*opts },
            None => *opts,
        }
    }

    /// The aim torques at time t (s), -0.0 for a passive shooter.
    #[inline(always)]
    pub fn aim(&self, t: f64) -> Aim {
        let Some(c) = &self.control else { return Aim { pitch: -0.0, yaw: -0.0 } };
        let d = self.history.delayed(t);
        let pitch = c.pitch.torque(d[0] - self.aim[0], d[1]);
        let yaw = if self.yaw.is_some() && c.yaw.is_active() { c.yaw.torque(d[2] - self.aim[1], d[3]) } else { -0.0 };
        Aim { pitch, yaw }
    }

    /// Keep an accepted step's dense output (active control only).
    #[inline]
    pub fn record<const N: usize>(&mut self, step: &Step<'_, N>) {
        if self.control.is_some() {
            self.history.push(step.t_old, step.t_new, step.y_old, step.dense());
        }
    }

    /// Keep the accepted step [t_old, t_new] given component by component
    /// (`component(i, out)` writes y_old and the dense-output coefficients of state
    /// component i), for callers that form only the components the history keeps
    /// (active control only).
    #[inline(always)]
    pub fn record_with(&mut self, t_old: f64, t_new: f64, component: impl FnMut(usize, &mut [f64])) {
        if self.control.is_some() {
            self.history.push_with(t_old, t_new, component);
        }
    }

    /// The aim error of state `y` has grown past [`UNSTABLE_AIM_ERROR`] under active
    /// control: the closed loop is unstable.
    #[inline]
    pub fn lost<const N: usize>(&self, y: &SVector<f64, N>) -> bool {
        self.control.is_some()
            && (!((y[1] - self.aim[0]).abs() <= UNSTABLE_AIM_ERROR)
                || self.yaw.is_some_and(|i| !((y[i] - self.aim[1]).abs() <= UNSTABLE_AIM_ERROR)))
    }

    /// The most dense-output steps the history held (0 passive).
    pub fn peak(&self) -> u64 {
        if self.control.is_some() {
            self.history.peak() as u64
        } else {
            0
        }
    }
}
