//! One trajectory of the man-gun model under a burst: segment by segment over the
//! burst's breakpoints, with the outputs the analyses need gathered on the fly.

use crate::error::CoreError;
use crate::models::burst::Burst;
use crate::solve::lanes::{solve_rows_single, LaneOut, RowSource, Run};
use nalgebra::SVector;

use std::cell::RefCell;
use std::ops::ControlFlow;

use crate::method::rk::{Fsal, Method, Observer, Solver, Stats, Status, Step};
use crate::method::tableau::{self, Tableau};
use crate::models::dynamics::{Drive, Dynamics};
use crate::models::params::Params;
use crate::models::planar::{Planar, N_PLANAR};
use crate::observe::summary::Summary;
use crate::solve::config::SolveConfig;
use crate::solve::delay::Delayed;
use crate::solve::walk::fsal_carries;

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

/// One validated trajectory as a row source of the lane engine.
struct OneRow<'a, M> {
    model: &'a M,
    burst: &'a Burst,
}

impl<M: Dynamics<N>, const N: usize> RowSource<N> for OneRow<'_, M> {
    type Model = M;

    fn row(&self, _i: usize) -> (M, Burst) {
        (*self.model, self.burst.clone())
    }
}

/// Solve one trajectory (the lane engine with a single lane).
///
/// `shot_angles` (len = rounds x [`crate::observe::shots::shot_values`] of the model) receives each shot's values at its
/// muzzle exit (planar: theta(t_k + barrel_time) - theta0, rad).
/// With `samples = Some((t_eval, out))`, `out` (len N * t_eval.len(), row-major by time)
/// receives the state at each sorted time in `t_eval` (s). `on_step` sees every
/// accepted step (t_new, y_new), for callers that keep the whole trajectory.
/// Inputs are assumed validated ([`Planar::new`], [`check_burst_fits`], [`SolveConfig::validate`]).
pub fn solve_into<M: Dynamics<N>, const N: usize>(
    model: &M,
    burst: &Burst,
    cfg: &SolveConfig,
    shot_angles: &mut [f64],
    samples: Option<(&[f64], &mut [f64])>,
    on_step: impl FnMut(f64, &SVector<f64, N>),
) -> Summary {
    solve_into_polled(model, burst, cfg, shot_angles, samples, on_step, || true).expect("never asked to stop")
}

/// [`solve_into`] that asks `poll()` every few microseconds of work whether to go
/// on; None if it said stop (for interrupts from the caller).
pub fn solve_into_polled<M: Dynamics<N>, const N: usize>(
    model: &M,
    burst: &Burst,
    cfg: &SolveConfig,
    shot_angles: &mut [f64],
    samples: Option<(&[f64], &mut [f64])>,
    mut on_step: impl FnMut(f64, &SVector<f64, N>),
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
        on_step: |_, t: f64, y: &SVector<f64, N>| on_step(t, y),
        poll,
    });
    done.then_some(summary[0])
}

/// One trajectory by the plain scalar integrator ([`Solver`] with the pair the options
/// name), segment by segment over the burst's breakpoints (and, under active control,
/// those shifted by the delay, with the history the delayed torques read), without
/// observers: the
/// reference the lane engine equals bit for bit (the tests) and is measured against
/// (the benches). Returns the status, y(t_end) and the counters.
pub fn solve_scalar<M: Dynamics<N>, const N: usize>(
    model: &M,
    burst: &Burst,
    cfg: &SolveConfig,
) -> (Status, SVector<f64, N>, Stats) {
    match cfg.opts.method {
        Method::Dopri5 => solve_scalar_with::<tableau::Dopri5, M, N>(model, burst, cfg),
        Method::Dop853 => solve_scalar_with::<tableau::Dop853, M, N>(model, burst, cfg),
    }
}

fn solve_scalar_with<T: Tableau, M: Dynamics<N>, const N: usize>(
    model: &M,
    burst: &Burst,
    cfg: &SolveConfig,
) -> (Status, SVector<f64, N>, Stats) {
    // The delayed control's history, read by the right-hand side and written by the
    // observer of accepted steps (never both at once).
    let delayed = RefCell::new(Delayed::default());
    delayed.borrow_mut().start(model, T::DENSE_COEFFS);
    let active = delayed.borrow().is_active();
    let mut solver = Solver::<T>::new(delayed.borrow().options(&cfg.opts));
    let mut y = model.initial_state();
    let mut walk = delayed.borrow().walk();
    let mut record = |step: &Step<'_, N>| {
        let mut d = delayed.borrow_mut();
        if d.lost(step.y_new) {
            return ControlFlow::Break(Status::ClosedLoopUnstable);
        }
        d.record(step);
        ControlFlow::Continue(())
    };
    // The last segment's force piece and FSAL stage, carried into the next segment
    // where the drive is the same there (walk::fsal_carries).
    let mut carry: Option<Fsal<N>> = None;
    let mut last_piece = None;
    while let Some(seg) = walk.next(burst, cfg.t_end) {
        let piece = seg.coeffs(&burst.device);
        let carries = |c: &Fsal<N>| last_piece.is_some_and(|old| fsal_carries(&old, c.t, || piece.gas(seg.t0), active));
        carry = carry.filter(carries);
        last_piece = Some(piece);
        let h0 = walk.start_step(&seg, solver.proposed_step());
        let f = |t, y: &SVector<f64, N>| model.rhs(Drive { gas: piece.gas(t), aim: delayed.borrow().aim(t) }, y);
        let observer: Option<&mut Observer<'_, N>> = if active { Some(&mut record) } else { None };
        let (status, _) = solver.integrate_segment_carried(f, seg.t0, seg.t1, &mut y, &mut carry, h0, observer);
        let (h_first, rejected) = solver.first_step();
        walk.learn(&seg, h_first, rejected);
        if status != Status::Success {
            let nhistory = delayed.borrow().peak();
            return (status, y, Stats { nhistory, ..solver.stats() });
        }
    }
    let nhistory = delayed.borrow().peak();
    (Status::Success, y, Stats { nhistory, ..solver.stats() })
}

/// Validate inputs and solve one planar trajectory; the convenience entry of the core:
/// the summary and each shot's bore angle theta - theta0 (rad).
pub fn solve(params: &Params, burst: &Burst, cfg: &SolveConfig) -> Result<(Summary, Vec<f64>), CoreError> {
    cfg.validate()?;
    check_burst_fits(burst, cfg.t_end)?;
    let model = Planar::new(params, cfg.gravity)?;
    let w = crate::observe::shots::shot_values(<Planar as Dynamics<N_PLANAR>>::DOF);
    let mut shots = crate::error::try_filled("shot angles", burst.rounds * w, 0.0)?;
    let summary = solve_into(&model, burst, cfg, &mut shots, None, |_, _| {});
    // The bore's angle of each shot (the launch's follows it in each shot's values).
    Ok((summary, shots.iter().step_by(w).copied().collect()))
}
