//! The segments a trajectory is integrated over: the burst's own (every pulse edge,
//! kink and muzzle exit, [`SegmentCursor`]) and, under a delayed control, each of those
//! breakpoints shifted by the delay tau_c, where the delayed terms kink (RETARD's
//! breakpoints of the first order). Shared by the lane engine and the scalar reference.

use crate::excitation::{Burst, Segment, SegmentCursor};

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
