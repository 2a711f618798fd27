//! A segment of a cycling trajectory (`crate::solve::cycle`) in two passes: the first
//! integrates to the next breakpoint and looks for the carrier's events on every accepted
//! step; if it finds one, the second retakes that step from its start to end exactly on the
//! event, whose action then applies. The pieces serve the scalar integrator's segment
//! ([`Cycle::segment`]) and the lane walk (`crate::solve::cycle_lanes`) alike.

use std::cell::RefCell;
use std::ops::ControlFlow;

use nalgebra::SVector;

use crate::method::rk::{Fsal, Solver, Status, Step};
use crate::method::tableau::Tableau;
use crate::models::carrier::Host;
use crate::solve::cycle::{Cycle, Forcing, Phase};
use crate::solve::cycle_events::Event;
use crate::solve::cycle_record::{model_part, Record};

/// One pass of a segment's integration (`Cycle::segment`): the first looks for events up to
/// the next breakpoint; the second, if one was found, retakes its step to end on it.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Pass<const NF: usize> {
    pub detect: bool,
    /// Its start and end (s), its first step (s; none: the integrator's estimate), the
    /// carrier's phase, f at the last accepted step's end, and the event found.
    pub start: f64,
    pub end: f64,
    pub h0: Option<f64>,
    pub phase: Phase,
    pub f_prev: SVector<f64, NF>,
    pub found: Option<(f64, Event)>,
    /// Until the first pass's first accepted step: whether to learn from it, against `h0`
    /// (`crate::solve::cycle_restarts`).
    pub learn: bool,
}

impl<M: Host<N>, const N: usize, const NF: usize> Cycle<'_, M, N, NF> {
    /// One segment from `t` (s) to the next breakpoint or the first event, whose action it
    /// applies: the time reached, or the failure and where. The first pass looks for events;
    /// one that found an event retakes its step from its start to end exactly there.
    pub(crate) fn segment<T: Tableau>(
        &mut self,
        solver: &mut Solver<T>,
        rec: &mut Record<'_, M, N, NF>,
        y: &mut SVector<f64, NF>,
        t: f64,
        forcing: &Forcing,
    ) -> Result<f64, (Status, f64)> {
        let mut pass = self.first_pass(forcing, t, y);
        loop {
            let mut carry = self.carry(&pass);
            let (start, end, h0, phase) = (pass.start, pass.end, pass.h0, pass.phase);
            let (status, reached) = {
                let this = RefCell::new(&mut *self);
                let f = |tt: f64, yy: &SVector<f64, NF>| this.borrow().deriv(phase, forcing, tt, yy);
                let mut observe = |step: &Step<'_, NF>| this.borrow_mut().on_step(&mut pass, forcing, step, rec);
                solver.integrate_segment_carried(f, start, end, y, &mut carry, h0, Some(&mut observe))
            };
            if status != Status::Success {
                return Err((status, reached));
            }
            if let Some(t) = self.pass_over(&mut pass, reached, y, rec) {
                return Ok(t);
            }
        }
    }

    /// A segment's first pass from `t` (s), state `y`: to the next breakpoint (or the end),
    /// looking for events. f there is evaluated once, the slope the recorder starts from.
    pub(crate) fn first_pass(&mut self, forcing: &Forcing, t: f64, y: &SVector<f64, NF>) -> Pass<NF> {
        let end = self.agenda.first().copied().unwrap_or(f64::INFINITY).min(self.t_stop);
        let f_prev = self.deriv(self.phase, forcing, t, y);
        self.extra_fev += 1;
        let h0 = (self.tuned && self.h_last > 0.0).then(|| self.restarts.first_step(self.h_last));
        Pass { detect: true, start: t, end, h0, phase: self.phase, f_prev, found: None, learn: h0.is_some() }
    }

    /// The FSAL stage a pass starts from: f at its start, when tuned (round one evaluates it).
    pub(crate) fn carry(&self, pass: &Pass<NF>) -> Option<Fsal<NF>> {
        self.tuned.then_some(Fsal { t: pass.start, f: pass.f_prev })
    }

    /// An accepted step of `pass`: the first pass looks for the earliest event in it (and
    /// stops there, the state at the step's start); then the delayed control's history,
    /// the recorder and the carrier's peaks.
    pub(crate) fn on_step(
        &mut self,
        pass: &mut Pass<NF>,
        forcing: &Forcing,
        step: &Step<'_, NF>,
        rec: &mut Record<'_, M, N, NF>,
    ) -> ControlFlow<Status> {
        if pass.detect {
            // A step cut to land on the segment's end is no guide to the next. The first
            // step passed the error test even if it holds an event, and is retaken.
            let uncut = step.t_new < pass.end;
            if let (true, true, Some(h0)) = (std::mem::take(&mut pass.learn), uncut, pass.h0) {
                self.restarts.learn(h0, step.t_new - step.t_old);
            }
            if let Some(ev) = self.locate(forcing, step) {
                pass.found = Some(ev);
                return ControlFlow::Break(Status::Success);
            }
            if uncut {
                self.h_last = step.t_new - step.t_old;
            }
        }
        if self.delayed.borrow().lost(&model_part::<N, NF>(step.y_new)) {
            return ControlFlow::Break(Status::ClosedLoopUnstable);
        }
        self.delayed.borrow_mut().record(step);
        // f at the step's end is the dense output's slope there (both pairs' continuous
        // extensions match the end derivatives), saving an evaluation per step.
        let h = step.t_new - step.t_old;
        let f_new = SVector::<f64, NF>::from_fn(|i, _| step.dense().eval_component_slope(step.y_old, 1.0, i).1 / h);
        rec.step(step, &pass.f_prev, &f_new);
        if matches!(pass.phase, Phase::Free | Phase::Contact) {
            self.peaks.step::<NF>(self.input.carrier, pass.phase == Phase::Contact, step, &pass.f_prev, &f_new, N);
        }
        pass.f_prev = f_new;
        ControlFlow::Continue(())
    }

    /// `pass` ended at `reached` (s) with success: on to the retake of an event found (from
    /// the start of its step to the event), or the segment is over: the event's action
    /// applied to `y`, and the time reached (`Some`).
    pub(crate) fn pass_over(
        &mut self,
        pass: &mut Pass<NF>,
        reached: f64,
        y: &mut SVector<f64, NF>,
        rec: &mut Record<'_, M, N, NF>,
    ) -> Option<f64> {
        // The end, or the start of the step that held the event (the state is there).
        let t = if !pass.detect || pass.found.is_none() { pass.end } else { reached };
        match pass.found {
            Some((te, _)) if pass.detect => {
                *pass = Pass {
                    detect: false,
                    start: t,
                    end: te,
                    h0: Some(te - t),
                    phase: self.phase,
                    learn: false,
                    ..*pass
                };
                None
            }
            Some((te, ev)) => {
                self.apply(ev, te, y, rec);
                Some(te)
            }
            None => Some(t),
        }
    }
}
