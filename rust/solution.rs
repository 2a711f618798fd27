//! What a solve is asked for and what it reports, shared by the lane engine and
//! its front ends (one trajectory, a batch) and imported by both from here.

use crate::dopri5::{Options, Stats, Status, Step};
use crate::error::{positive, CoreError};
use crate::model::Gravity;

/// Settings shared by every trajectory of a solve or batch.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SolveConfig {
    /// End of the simulation (s).
    pub t_end: f64,
    pub gravity: Gravity,
    pub opts: Options,
}

impl Default for SolveConfig {
    fn default() -> Self {
        SolveConfig { t_end: 0.3, gravity: Gravity::Compensated, opts: Options::default() }
    }
}

impl SolveConfig {
    pub fn validate(&self) -> Result<(), CoreError> {
        positive("t_end", self.t_end)?;
        positive("rtol", self.opts.rtol)?;
        positive("atol", self.opts.atol)?;
        if self.opts.max_steps == 0 {
            return Err(CoreError::value("max_steps", 0.0, ">= 1"));
        }
        Ok(())
    }
}

/// Scalar outputs of one trajectory. On failure every physical output is NaN.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Summary {
    /// theta(t_end) - theta0 (rad): the paper's objective.
    pub theta_end: f64,
    /// State at t_end (m, rad, m/s, rad/s).
    pub y_end: [f64; 4],
    /// Largest rearward recoil max(X0 - x) (m).
    pub peak_recoil: f64,
    /// Largest muzzle rise max(theta - theta0) (rad).
    pub peak_pitch: f64,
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
    pub fn status_message(&self) -> String {
        match self.status {
            Status::Success => self.status.message().to_string(),
            other => format!("{} (stopped at t = {} s)", other.message(), self.t_reached),
        }
    }

    pub(crate) fn failed(status: Status, t: f64, stats: Stats) -> Self {
        Summary {
            theta_end: f64::NAN,
            y_end: [f64::NAN; 4],
            peak_recoil: f64::NAN,
            peak_pitch: f64::NAN,
            stats,
            status,
            t_reached: t,
        }
    }
}

/// The extremum of component `i` inside one step, where its derivative (component
/// `i + 2`) changes sign, located on the dense output by the Illinois method.
pub fn refine_extremum(step: &Step<'_, 4>, i: usize) -> f64 {
    let d = |t: f64| step.eval(t)[i + 2];
    let (mut a, mut b) = (step.t_old, step.t_new);
    let (mut fa, mut fb) = (step.y_old[i + 2], step.y_new[i + 2]);
    let mut side = 0;
    for _ in 0..60 {
        let c = (a * fb - b * fa) / (fb - fa);
        let fc = d(c);
        if fc == 0.0 || (b - a).abs() <= 4.0 * f64::EPSILON * b.abs() {
            a = c;
            b = c;
            break;
        }
        if (fc > 0.0) == (fb > 0.0) {
            b = c;
            fb = fc;
            if side == 1 {
                fa *= 0.5;
            }
            side = 1;
        } else {
            a = c;
            fa = fc;
            if side == -1 {
                fb *= 0.5;
            }
            side = -1;
        }
    }
    step.eval(0.5 * (a + b))[i]
}
