//! The step control of L trajectories side by side, in structure-of-arrays form: each
//! lane's time, step, segment end, controller memory, flags and counters are columns,
//! and the checks before an attempt, the accept/reject decision and the move to the
//! step's end are per-lane selects over those columns, with no branch on a lane's
//! outcome. The scalar [`crate::method::rk::Solver`] runs the same type with one lane (its
//! decision as branches, checked to decide alike), so a trajectory's step sizes are the
//! same bits in both. A solve's outcome ([`Status`]) and work counters ([`Stats`]) live
//! here too, as the step control is what ends a solve and counts its work.

use crate::method::fastmath::{exp_ctrl, ln_ctrl};
use crate::method::tableau::Tableau;

/// ln(1e-4): Hairer keeps facold >= 1e-4.
const LN_FACOLD_MIN: f64 = -9.210340371976182;

/// Outcome of a solve.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u8)]
pub enum Status {
    Success = 0,
    MaxStepsReached = 1,
    StepSizeUnderflow = 2,
    NonFiniteState = 3,
    /// Under the shooter's active control the aim error grew past a radian.
    ClosedLoopUnstable = 4,
}

impl Status {
    /// Every status with its name, in code order: the one list (the Python `Status` enum
    /// is checked against it when the package loads).
    pub const ALL: [(Status, &'static str); 5] = [
        (Status::Success, "SUCCESS"),
        (Status::MaxStepsReached, "MAX_STEPS_REACHED"),
        (Status::StepSizeUnderflow, "STEP_SIZE_UNDERFLOW"),
        (Status::NonFiniteState, "NON_FINITE_STATE"),
        (Status::ClosedLoopUnstable, "CLOSED_LOOP_UNSTABLE"),
    ];

    pub fn message(self) -> &'static str {
        match self {
            Status::Success => "The solver successfully reached the end of the integration interval.",
            Status::MaxStepsReached => "The maximum number of steps was reached before t_end.",
            Status::StepSizeUnderflow => {
                "The step size fell below the floating-point resolution of t (the problem may be too stiff or singular)."
            }
            Status::NonFiniteState => "The state became non-finite (NaN or infinity).",
            Status::ClosedLoopUnstable => {
                "The shooter's closed loop is unstable: the linearised delayed aim loop has roots in the right \
                 half-plane, or the aim error grew past 1 rad (the gains are too high for the reaction delay \
                 tau_c, or the burst overwhelms the shooter)."
            }
        }
    }
}

/// Work counters, accumulated over all segments of a solve.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Stats {
    pub nfev: u64,
    /// Attempted steps (accepted + rejected).
    pub nsteps: u64,
    pub naccepted: u64,
    pub nrejected: u64,
    /// The most accepted steps a delay equation's history held at once (0 without a
    /// delay): the bound of its memory.
    pub nhistory: u64,
}

/// Lanes as a bit set (lane l is bit l): what the scalar follow-up walks over.
pub type LaneBits = u32;

/// The set bits of `bits`, lowest first.
#[inline(always)]
pub fn lanes_of(mut bits: LaneBits) -> impl Iterator<Item = usize> {
    std::iter::from_fn(move || {
        (bits != 0).then(|| {
            let l = bits.trailing_zeros() as usize;
            bits &= bits - 1;
            l
        })
    })
}

/// A per-lane flag column as a bit set.
#[inline(always)]
pub fn bits_of<const L: usize>(m: &[bool; L]) -> LaneBits {
    let mut b = 0;
    for l in 0..L {
        b |= (m[l] as LaneBits) << l;
    }
    b
}

/// What the controller makes of the error ratios `err` (before the accept/reject
/// decision), per lane: `ln_err` (the new `ln_facold` on acceptance, before its floor),
/// the step divisor after an acceptance (err^expo1 / facold^beta / safe, clamped) and
/// after a rejection (err^expo1 / safe, capped). One `ln` and two `exp`s per lane, in
/// plain lane loops the compiler vectorizes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Factors<const L: usize> {
    pub ln_err: [f64; L],
    pub accept: [f64; L],
    pub reject: [f64; L],
}

impl<const L: usize> Factors<L> {
    #[inline(always)]
    pub fn of<T: Tableau>(err: &[f64; L], ln_facold: &[f64; L]) -> Self {
        let mut f = Factors { ln_err: [0.0; L], accept: [0.0; L], reject: [0.0; L] };
        for l in 0..L {
            // err is finite and positive here; an overflowed err takes the hard cut in `judge`.
            let ln_err = ln_ctrl(err[l].max(1e-300));
            f.ln_err[l] = ln_err;
            f.accept[l] = (exp_ctrl(T::EXPO1 * ln_err - T::BETA * ln_facold[l]) / T::SAFE)
                .clamp(1.0 / T::FAC_MAX, 1.0 / T::FAC_MIN);
            f.reject[l] = (exp_ctrl(T::EXPO1 * ln_err) / T::SAFE).min(1.0 / T::FAC_MIN);
        }
        f
    }
}

/// The lanes an attempt runs (`go`) and those that cannot step (`max_steps`, `underflow`).
#[derive(Debug, Clone, Copy)]
pub struct Attempt<const L: usize> {
    pub go: [bool; L],
    pub max_steps: LaneBits,
    pub underflow: LaneBits,
}

impl<const L: usize> Attempt<L> {
    /// Lanes that cannot step, with why: the step limit first, as the checks run.
    pub fn failures(&self) -> impl Iterator<Item = (usize, Status)> {
        let (m, u) = (self.max_steps, self.underflow & !self.max_steps);
        lanes_of(m).map(|l| (l, Status::MaxStepsReached)).chain(lanes_of(u).map(|l| (l, Status::StepSizeUnderflow)))
    }
}

/// The step control of L trajectories (see the module's doc): where each stands
/// (t, h, its segment's end), the accept/reject decision, landing exactly on a
/// segment's end, the PI controller's memory and the work counters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LaneControl<const L: usize> {
    /// Time reached (s).
    pub t: [f64; L],
    /// Step to attempt next (s).
    pub h: [f64; L],
    t_seg_end: [f64; L],
    /// Largest step (s), per lane (a delayed control caps it at its delay).
    h_max: [f64; L],
    /// ln of the last accepted error ratio (the PI controller's memory).
    ln_facold: [f64; L],
    /// Step after the accepted attempt in flight.
    h_next: [f64; L],
    /// The attempt in flight lands on the segment's end.
    last: [bool; L],
    rejected_last: [bool; L],
    /// The segment's first accepted step (s), the lanes still before it (`first_open`) and
    /// those whose attempts before it were rejected: what a segment teaches the next one
    /// like it. Bit sets, touched only while a lane has just restarted.
    first_h: [f64; L],
    first_open: LaneBits,
    first_rejected: LaneBits,
    nfev: [u64; L],
    nsteps: [u64; L],
    naccepted: [u64; L],
    nrejected: [u64; L],
}

impl<const L: usize> Default for LaneControl<L> {
    fn default() -> Self {
        LaneControl {
            t: [0.0; L],
            h: [0.0; L],
            t_seg_end: [0.0; L],
            h_max: [f64::INFINITY; L],
            ln_facold: [LN_FACOLD_MIN; L],
            h_next: [0.0; L],
            last: [false; L],
            rejected_last: [false; L],
            first_h: [0.0; L],
            first_open: 0,
            first_rejected: 0,
            nfev: [0; L],
            nsteps: [0; L],
            naccepted: [0; L],
            nrejected: [0; L],
        }
    }
}

impl<const L: usize> LaneControl<L> {
    /// Lane `l` starts a new trajectory whose steps are at most `h_max` (s).
    #[inline(always)]
    pub fn reset(&mut self, l: usize, h_max: f64) {
        self.t[l] = 0.0;
        self.h[l] = 0.0;
        self.t_seg_end[l] = 0.0;
        self.h_max[l] = h_max;
        self.ln_facold[l] = LN_FACOLD_MIN;
        self.h_next[l] = 0.0;
        self.last[l] = false;
        self.rejected_last[l] = false;
        self.first_h[l] = 0.0;
        self.first_open &= !(1 << l);
        self.first_rejected &= !(1 << l);
        self.nfev[l] = 0;
        self.nsteps[l] = 0;
        self.naccepted[l] = 0;
        self.nrejected[l] = 0;
    }

    /// Lane `l` starts the smooth segment [t0, t1] with first step `h` (the counters and
    /// the controller memory carry over from earlier segments).
    #[inline(always)]
    pub fn begin_segment(&mut self, l: usize, t0: f64, t1: f64, h: f64) {
        self.t[l] = t0;
        self.t_seg_end[l] = t1;
        self.h[l] = h;
        self.rejected_last[l] = false;
        self.first_h[l] = 0.0;
        self.first_open |= 1 << l;
        self.first_rejected &= !(1 << l);
    }

    /// The checks before an attempt of the `active` lanes: the step limit, step-size
    /// underflow, and stretching the step to land on the segment's end. The lanes that
    /// pass (`go`) count the attempt; the others are reported and left as they were.
    #[inline(always)]
    pub fn before_attempt(&mut self, active: &[bool; L], max_steps: u64) -> Attempt<L> {
        let mut a = Attempt { go: [false; L], max_steps: 0, underflow: 0 };
        for l in 0..L {
            let (t, h) = (self.t[l], self.h[l]);
            let maxed = self.nsteps[l] >= max_steps;
            let under = 0.1 * h.abs() <= t.abs() * f64::EPSILON || h <= f64::MIN_POSITIVE;
            let go = active[l] & !maxed & !under;
            let last = t + 1.01 * h >= self.t_seg_end[l];
            self.last[l] = if go { last } else { self.last[l] };
            self.h[l] = if go & last { self.t_seg_end[l] - t } else { h };
            self.nsteps[l] += go as u64;
            a.go[l] = go;
            a.max_steps |= ((active[l] & maxed) as LaneBits) << l;
            a.underflow |= ((active[l] & under) as LaneBits) << l;
        }
        a
    }

    /// The controller's memory, for [`Factors::of`].
    #[inline(always)]
    pub fn ln_facold(&self) -> &[f64; L] {
        &self.ln_facold
    }

    /// Count `n` evaluations of the right-hand side in each lane of `go`.
    #[inline(always)]
    pub fn add_evaluations(&mut self, go: &[bool; L], n: u64) {
        for l in 0..L {
            self.nfev[l] += go[l] as u64 * n;
        }
    }

    /// Count `n` evaluations of the right-hand side in lane `l`.
    #[inline(always)]
    pub fn add_lane_evaluations(&mut self, l: usize, n: u64) {
        self.nfev[l] += n;
    }

    /// The error test of the attempt in the lanes of `go`, with error ratios `err` (the
    /// pair's scaled error estimates) and their controller factors `fac`. Returns the
    /// lanes that accept and the time each reaches (the segment's end when it lands
    /// there); a rejection already shrinks `h` for the retry.
    #[inline(always)]
    pub fn judge<T: Tableau>(&mut self, err: &[f64; L], fac: &Factors<L>, go: &[bool; L]) -> ([bool; L], [f64; L]) {
        if L == 1 {
            return self.judge_one::<T>(err, fac, go);
        }
        let mut accepted = [false; L];
        let mut t_new = [0.0; L];
        for l in 0..L {
            let (e, h) = (err[l], self.h[l]);
            // A step too large for the dynamics (overflow): shrink hard and retry.
            let overflow = go[l] & !e.is_finite();
            let accept = go[l] & (e <= 1.0);
            let reject = go[l] & !overflow & !accept;
            // PI (Lund) stabilisation with the previous error ratio.
            let h_new = (h / fac.accept[l]).min(self.h_max[l]);
            let h_new = if self.rejected_last[l] { h_new.min(h) } else { h_new };
            self.ln_facold[l] = if accept { fac.ln_err[l].max(LN_FACOLD_MIN) } else { self.ln_facold[l] };
            self.h_next[l] = if accept { h_new } else { self.h_next[l] };
            self.h[l] = if overflow {
                h * T::FAC_MIN
            } else if reject {
                h / fac.reject[l]
            } else {
                h
            };
            self.rejected_last[l] |= overflow | reject;
            self.nrejected[l] += (overflow | (reject & (self.naccepted[l] >= 1))) as u64;
            self.naccepted[l] += accept as u64;
            t_new[l] = if self.last[l] { self.t_seg_end[l] } else { self.t[l] + h };
            accepted[l] = accept;
        }
        self.note_first(&accepted, go);
        (accepted, t_new)
    }

    /// The first accepted step of the lanes that just restarted, and whether attempts
    /// before it were rejected (after the decision: an accepted lane's `h` is the step it
    /// took). Most attempts have no such lane and cost one test.
    #[inline(always)]
    fn note_first(&mut self, accepted: &[bool; L], go: &[bool; L]) {
        for l in lanes_of(self.first_open) {
            if accepted[l] {
                self.first_h[l] = self.h[l];
                self.first_open &= !(1 << l);
            } else if go[l] {
                self.first_rejected |= 1 << l;
            }
        }
    }

    /// [`LaneControl::judge`] for one lane (the scalar integrator), as branches: one
    /// division on either outcome where the select form computes both, which costs a
    /// single trajectory 2-3 % (the lanes' form divides all lanes at once). The same
    /// decisions bit for bit (`lanes_decide_as_each_lane_alone`).
    #[inline(always)]
    fn judge_one<T: Tableau>(&mut self, err: &[f64; L], fac: &Factors<L>, go: &[bool; L]) -> ([bool; L], [f64; L]) {
        let (mut accepted, mut t_new) = ([false; L], [0.0; L]);
        let (e, h) = (err[0], self.h[0]);
        t_new[0] = if self.last[0] { self.t_seg_end[0] } else { self.t[0] + h };
        if !go[0] {
        } else if !e.is_finite() {
            // A step too large for the dynamics (overflow): shrink hard and retry.
            self.h[0] = h * T::FAC_MIN;
            self.rejected_last[0] = true;
            self.nrejected[0] += 1;
        } else if e <= 1.0 {
            // PI (Lund) stabilisation with the previous error ratio.
            let mut h_new = (h / fac.accept[0]).min(self.h_max[0]);
            if self.rejected_last[0] {
                h_new = h_new.min(h);
            }
            self.ln_facold[0] = fac.ln_err[0].max(LN_FACOLD_MIN);
            self.h_next[0] = h_new;
            self.naccepted[0] += 1;
            accepted[0] = true;
        } else {
            self.h[0] = h / fac.reject[0];
            self.rejected_last[0] = true;
            self.nrejected[0] += (self.naccepted[0] >= 1) as u64;
        }
        self.note_first(&accepted, go);
        (accepted, t_new)
    }

    /// Move the lanes of `moved` to the ends of their accepted steps, `t_new` (once their
    /// new states passed the caller's checks); within a segment, take the controller's
    /// next step.
    #[inline(always)]
    pub fn advance(&mut self, moved: &[bool; L], t_new: &[f64; L]) {
        for l in 0..L {
            let within = moved[l] & !self.last[l];
            self.t[l] = if moved[l] { t_new[l] } else { self.t[l] };
            self.h[l] = if within { self.h_next[l] } else { self.h[l] };
            self.rejected_last[l] &= !within;
        }
    }

    /// The lanes whose attempt in flight lands on their segment's end.
    #[inline(always)]
    pub fn ends_segment(&self) -> LaneBits {
        bits_of(&self.last)
    }

    /// The step lane `l`'s controller proposed after its last accepted one (s): where a
    /// segment that continues the motion starts, instead of a fresh initial-step estimate.
    #[inline(always)]
    pub fn proposed(&self, l: usize) -> f64 {
        self.h_next[l]
    }

    /// Lane `l`'s first accepted step in its segment (s, 0 before it) and whether attempts
    /// before it were rejected.
    #[inline(always)]
    pub fn first_step(&self, l: usize) -> (f64, bool) {
        (self.first_h[l], self.first_rejected >> l & 1 == 1)
    }

    /// Lane `l`'s work counters (`nhistory` left 0).
    pub fn stats(&self, l: usize) -> Stats {
        Stats {
            nfev: self.nfev[l],
            nsteps: self.nsteps[l],
            naccepted: self.naccepted[l],
            nrejected: self.nrejected[l],
            nhistory: 0,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::method::tableau::Dopri5;

    /// Four lanes step for step against four one-lane controls (the scalar integrator's)
    /// on the same error ratios, with overflows, rejections, segment ends and idle lanes:
    /// the selects over lanes decide exactly as each lane alone.
    #[test]
    fn lanes_decide_as_each_lane_alone() {
        let mut state: u64 = 12345;
        let mut uniform = || {
            state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        let mut four = LaneControl::<4>::default();
        let mut one = [LaneControl::<1>::default(); 4];
        for l in 0..4 {
            four.reset(l, 0.01 + 0.01 * l as f64);
            one[l].reset(0, 0.01 + 0.01 * l as f64);
            four.begin_segment(l, 0.0, 0.05, 1e-3);
            one[l].begin_segment(0, 0.0, 0.05, 1e-3);
        }
        for round in 0..2000 {
            let active = [round % 7 != 3, true, round % 5 != 0, true];
            let a4 = four.before_attempt(&active, 1500);
            let mut err = [0.0; 4];
            for l in 0..4 {
                let u = uniform();
                err[l] = if u < 0.02 {
                    f64::INFINITY
                } else if u < 0.03 {
                    f64::NAN
                } else {
                    3.0 * uniform()
                };
            }
            let f4 = Factors::of::<Dopri5>(&err, four.ln_facold());
            let ends4 = four.ends_segment();
            let (acc4, t4) = four.judge::<Dopri5>(&err, &f4, &a4.go);
            four.advance(&acc4, &t4);
            for l in 0..4 {
                let a1 = one[l].before_attempt(&[active[l]], 1500);
                assert_eq!(a1.go[0], a4.go[l]);
                assert_eq!(a1.max_steps | a1.underflow != 0, (a4.max_steps | a4.underflow) >> l & 1 == 1);
                let f1 = Factors::of::<Dopri5>(&[err[l]], one[l].ln_facold());
                assert_eq!(one[l].ends_segment() != 0, ends4 >> l & 1 == 1);
                let (acc1, t1) = one[l].judge::<Dopri5>(&[err[l]], &f1, &a1.go);
                assert_eq!(acc1[0], acc4[l]);
                one[l].advance(&acc1, &t1);
                assert_eq!(one[l].t[0].to_bits(), four.t[l].to_bits());
                assert_eq!(one[l].h[0].to_bits(), four.h[l].to_bits());
                assert_eq!(one[l].stats(0), four.stats(l));
                assert_eq!(one[l].first_step(0), four.first_step(l));
                // A lane at its segment's end starts the next one; one that cannot step restarts.
                if (a4.max_steps | a4.underflow) >> l & 1 == 1 {
                    let t0 = four.t[l];
                    four.begin_segment(l, t0, t0 + 0.05, 1e-3);
                    one[l].begin_segment(0, t0, t0 + 0.05, 1e-3);
                } else if acc4[l] && ends4 >> l & 1 == 1 {
                    let (t0, h) = (four.t[l], four.proposed(l));
                    four.begin_segment(l, t0, t0 + 0.05, h);
                    one[l].begin_segment(0, t0, t0 + 0.05, h);
                }
            }
        }
        // Every outcome was met.
        let s = four.stats(1);
        assert!(s.naccepted > 500 && s.nrejected > 200, "{s:?}");
    }

    #[test]
    fn failures_name_the_step_limit_first() {
        let mut c = LaneControl::<2>::default();
        c.reset(0, 1.0);
        c.reset(1, 1.0);
        c.begin_segment(0, 1.0, 2.0, 0.0);
        c.begin_segment(1, 0.0, 1.0, 0.1);
        let a = c.before_attempt(&[true, true], 0);
        assert_eq!(a.go, [false, false]);
        let f: Vec<_> = a.failures().collect();
        assert_eq!(f, vec![(0, Status::MaxStepsReached), (1, Status::MaxStepsReached)]);
        let a = c.before_attempt(&[true, true], 10);
        assert_eq!(a.failures().collect::<Vec<_>>(), vec![(0, Status::StepSizeUnderflow)]);
        assert_eq!(a.go, [false, true]);
    }
}
