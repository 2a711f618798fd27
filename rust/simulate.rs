//! One trajectory of the man-gun model under a burst: segment by segment over the
//! excitation's breakpoints, with the outputs the analyses need gathered on the fly.

use crate::dopri5::{Options, Stats, Status, Step};
use crate::error::{positive, CoreError};
use crate::excitation::Burst;
use crate::lanes::{solve_rows_single, LaneOut, RowSource, Run};
use crate::model::{Gravity, ManGun, State};
use crate::params::Params;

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

/// Check the burst against the run length: every shot's muzzle exit must fall
/// inside [0, t_end], otherwise its shot angle would be undefined.
pub fn check_burst_fits(burst: &Burst, t_end: f64) -> Result<(), CoreError> {
    burst.validate()?;
    let last_exit = burst.muzzle_exit(burst.rounds - 1);
    if last_exit > t_end {
        return Err(CoreError::InvalidInput(format!(
            "`t_end` ({t_end} s) ends before the muzzle exit of the last shot ({last_exit} s = \
             shot {} at {} s + barrel_time {} s); raise t_end or lower rounds",
            burst.rounds,
            burst.shot_time(burst.rounds - 1),
            burst.barrel_time
        )));
    }
    Ok(())
}

/// The extremum of component `i` inside one step, where its derivative (component
/// `i + 2`) changes sign, located on the dense output by the Illinois method.
pub(crate) fn refine_extremum(step: &Step<'_, 4>, i: usize) -> f64 {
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

/// One validated trajectory as a row source of the lane engine.
struct OneRow<'a> {
    model: &'a ManGun,
    burst: &'a Burst,
}

impl RowSource for OneRow<'_> {
    fn row(&self, _i: usize) -> (ManGun, Burst) {
        (*self.model, self.burst.clone())
    }
}

/// Solve one trajectory (the lane engine with a single lane).
///
/// `shot_angles` (len = rounds) receives theta(t_k + barrel_time) - theta0 (rad).
/// With `samples = Some((t_eval, out))`, `out` (len 4 * t_eval.len(), row-major by time)
/// receives the state at each sorted time in `t_eval` (s). `on_step` sees every
/// accepted step (t_new, y_new), for callers that keep the whole trajectory.
/// Inputs are assumed validated ([`ManGun::new`], [`check_burst_fits`], [`SolveConfig::validate`]).
pub fn solve_into(
    model: &ManGun,
    burst: &Burst,
    cfg: &SolveConfig,
    shot_angles: &mut [f64],
    samples: Option<(&[f64], &mut [f64])>,
    on_step: impl FnMut(f64, &State),
) -> Summary {
    solve_into_polled(model, burst, cfg, shot_angles, samples, on_step, || true).expect("never asked to stop")
}

/// [`solve_into`] that asks `poll()` every few microseconds of work whether to go
/// on; None if it said stop (for interrupts from the caller).
pub fn solve_into_polled(
    model: &ManGun,
    burst: &Burst,
    cfg: &SolveConfig,
    shot_angles: &mut [f64],
    samples: Option<(&[f64], &mut [f64])>,
    mut on_step: impl FnMut(f64, &State),
    poll: impl FnMut() -> bool,
) -> Option<Summary> {
    let mut summary = [Summary::default()];
    let (t_eval, samples): (&[f64], Option<&mut [f64]>) = match samples {
        Some((t, s)) => (t, Some(s)),
        None => (&[], None),
    };
    let done = solve_rows_single(Run {
        rows: &OneRow { model, burst },
        range: 0..1,
        cfg,
        t_eval,
        rounds: burst.rounds,
        out: LaneOut { summaries: &mut summary, shot_angles, samples },
        on_step: |_, t: f64, y: &State| on_step(t, y),
        poll,
    });
    done.then_some(summary[0])
}

/// Validate inputs and solve one trajectory; the convenience entry of the core.
pub fn solve(params: &Params, burst: &Burst, cfg: &SolveConfig) -> Result<(Summary, Vec<f64>), CoreError> {
    cfg.validate()?;
    check_burst_fits(burst, cfg.t_end)?;
    let model = ManGun::new(params, cfg.gravity)?;
    let mut shots = crate::error::try_filled("shot angles", burst.rounds, 0.0)?;
    let summary = solve_into(&model, burst, cfg, &mut shots, None, |_, _| {});
    Ok((summary, shots))
}
