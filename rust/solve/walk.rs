//! The segments a trajectory is integrated over: the burst's own (every pulse edge,
//! kink and muzzle exit, [`SegmentCursor`]) and, under a delayed control, each of those
//! breakpoints shifted by the delay tau_c, where the delayed terms kink (RETARD's
//! breakpoints of the first order), and the first step each segment starts with when an
//! earlier one like it taught one ([`FirstSteps`]). Shared by the lane engine and the
//! scalar reference.

use crate::models::burst::Burst;
use crate::models::device::Gas;
use crate::models::pulse::PieceCoeffs;
use crate::models::segments::{Segment, SegmentCursor};

/// Whether a segment whose drive at its start is `new_gas()` (N; the new force piece at
/// t0, evaluated only for a constant old piece) may take the FSAL stage of the step that ended the segment before (force piece
/// `old`, evaluated at `t_fsal`, that step's t + h, which can be an ulp off t0) as
/// f(t0, y), saving the restart's evaluation. The model is autonomous but for its drive,
/// so it may when the drive is the same to the bit. Only a constant old piece is tried
/// (a force-free gap before a pulse rising from zero: its gas costs nothing to evaluate;
/// a varying piece meets the next one's start exactly only by chance), and never a
/// delayed aim (its history lookup may already see the step just recorded, so an active
/// control always restarts). The one rule of the lane engine and the scalar integrator.
#[inline]
pub fn fsal_carries(old: &PieceCoeffs, t_fsal: f64, new_gas: impl FnOnce() -> Gas, aim_active: bool) -> bool {
    !aim_active && old.is_constant() && old.gas(t_fsal).same_bits(&new_gas())
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SegmentWalk {
    burst: SegmentCursor,
    /// A second walk over the same burst whose segment starts, plus tau, are the
    /// shifted breakpoints.
    shadow: SegmentCursor,
    /// The delay (s); 0 for none.
    tau: f64,
    /// The next shifted breakpoint not yet passed (s); -inf before the first.
    kink: f64,
    /// The rest of a segment split at a shifted breakpoint, returned next.
    rest: Option<Segment>,
    first: FirstSteps,
}

/// Parts of a shot told apart by [`FirstSteps`] (a pulse of more pieces shares the last).
const SLOTS: usize = 8;

/// The first steps a burst's like segments (the same part of every shot, [`Segment::slot`])
/// hand on. A segment whose first attempt failed the error test hands the step that was
/// then accepted to the next segment like it, which starts from that step instead of
/// Hairer's initial-step estimate: the estimate's extra evaluation is saved and its
/// rejections are not repeated shot after shot. A segment whose first attempt passed leaves
/// the estimate to the next one. (At rtol 1e-6 Hairer's estimate overshoots each later
/// pulse of the default burst twice over; docs/performance.md has the work-precision table.)
#[derive(Debug, Clone, Copy, PartialEq, Default)]
struct FirstSteps {
    /// The step to start each slot with (s), 0 for none.
    h: [f64; SLOTS],
}

impl FirstSteps {
    fn index(seg: &Segment) -> usize {
        seg.slot.min(SLOTS - 1)
    }
}

impl SegmentWalk {
    /// A walk from t = 0 with delayed breakpoints at `tau` (s) after the burst's, or
    /// none for `tau` = None.
    pub fn new(tau: Option<f64>) -> Self {
        SegmentWalk {
            burst: SegmentCursor::default(),
            shadow: SegmentCursor::default(),
            tau: tau.unwrap_or(0.0),
            kink: f64::NEG_INFINITY,
            rest: None,
            first: FirstSteps::default(),
        }
    }

    /// The step (s) to start `seg` with, None to estimate one (Hairer's initial step): a
    /// segment that continues the motion keeps `proposed`, the integrator's proposed step
    /// (s, if it has one); another starts from the first step a segment like it taught.
    /// The one rule of the lane engine and the scalar integrator.
    #[inline]
    pub fn start_step(&self, seg: &Segment, proposed: f64) -> Option<f64> {
        let h = if seg.continues { proposed } else { self.first.h[FirstSteps::index(seg)] };
        (h > 0.0).then_some(h)
    }

    /// What `seg` taught: its first accepted step `h` (s), and whether attempts before it
    /// failed the error test (`rejected`).
    #[inline]
    pub fn learn(&mut self, seg: &Segment, h: f64, rejected: bool) {
        if !seg.continues {
            self.first.h[FirstSteps::index(seg)] = if rejected { h } else { 0.0 };
        }
    }

    /// The next segment in [0, t_end], or None after the last. A segment cut at a
    /// shifted breakpoint continues the motion (the force is smooth there): its second
    /// part keeps the step size (`continues`).
    pub fn next(&mut self, burst: &Burst, t_end: f64) -> Option<Segment> {
        let seg = match self.rest.take() {
            Some(s) => s,
            None => self.burst.next(burst, t_end)?,
        };
        if self.tau == 0.0 {
            return Some(seg);
        }
        while self.kink <= seg.t0 {
            self.kink = match self.shadow.next(burst, t_end) {
                Some(s) => s.t0 + self.tau,
                None => f64::INFINITY,
            };
        }
        // A shifted breakpoint within rounding of the segment's ends (a delay that is a
        // multiple of the period puts them on the burst's own) is that end: cutting there
        // would leave a sliver the integrator cannot step.
        let sliver = 1e3 * f64::EPSILON * seg.t1.abs();
        if self.kink - seg.t0 > sliver && seg.t1 - self.kink > sliver {
            self.rest = Some(Segment { t0: self.kink, continues: true, ..seg });
            return Some(Segment { t1: self.kink, ..seg });
        }
        Some(seg)
    }
}

impl Default for SegmentWalk {
    fn default() -> Self {
        SegmentWalk::new(None)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::models::pulse::Piece;

    fn seg(slot: usize, continues: bool) -> Segment {
        Segment { t0: 0.0, t1: 1.0, piece: Piece::Zero, jet: false, continues, slot }
    }

    #[test]
    fn a_rejected_first_attempt_teaches_the_next_like_segment() {
        let mut w = SegmentWalk::new(None);
        assert_eq!(w.start_step(&seg(1, false), 0.0), None);
        // Accepted at the first try: nothing to teach.
        w.learn(&seg(1, false), 1e-3, false);
        assert_eq!(w.start_step(&seg(1, false), 0.0), None);
        // Rejected first: the next segment of the same slot starts from what was accepted,
        // another slot does not, nor does a segment that continues the motion.
        w.learn(&seg(1, false), 4e-4, true);
        assert_eq!(w.start_step(&seg(1, false), 0.0), Some(4e-4));
        assert_eq!(w.start_step(&seg(2, false), 0.0), None);
        assert_eq!(w.start_step(&seg(1, true), 0.0), None);
        assert_eq!(w.start_step(&seg(1, true), 7e-4), Some(7e-4));
        // A continuing segment teaches nothing; a later first-try success forgets.
        w.learn(&seg(1, true), 9e-4, true);
        assert_eq!(w.start_step(&seg(1, false), 0.0), Some(4e-4));
        w.learn(&seg(1, false), 4e-4, false);
        assert_eq!(w.start_step(&seg(1, false), 0.0), None);
        // Pulses of many pieces share the last slot.
        w.learn(&seg(40, false), 2e-5, true);
        assert_eq!(w.start_step(&seg(SLOTS - 1, false), 0.0), Some(2e-5));
    }
}
