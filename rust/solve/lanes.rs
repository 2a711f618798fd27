//! The lane engine: L trajectories advance in lockstep, one attempted step each per
//! iteration, of either embedded pair (generic over the [`crate::method::tableau::Tableau`]:
//! DOPRI5 or DOP853). Every lane keeps its own step size, segment, controller memory
//! and accept/reject decision; a lane whose trajectory ends is refilled with the
//! next row. The stage arithmetic runs over `[f64; L]` columns (structure of
//! arrays) so that it vectorizes; everything per lane is plain scalar code.
//!
//! The engine is generic over the model ([`crate::models::dynamics::Dynamics`], state size N);
//! what it records on an accepted step is the observers' ([`crate::observe`]).
//! Each lane's arithmetic is exactly that of the scalar [`crate::method::rk::Solver`] of the
//! same pair on the model's right-hand side: the same step control, the same stage and
//! solution sums ([`crate::method::combine`]) and error terms, without fused multiply-adds, so
//! a trajectory's bits do not depend on L, on its neighbours or on the CPU's vector
//! width (checked by `tests/rust/core.rs`).

use std::ops::Range;

use nalgebra::SVector;

use crate::method::combine::{solution, stage_input};
use crate::method::rk::{error_ratios, initial_step, Method, Options, Stats, Status, Step};
use crate::method::simd::F;
use crate::method::stepcontrol::{bits_of, lanes_of, Attempt, Factors, LaneControl};
use crate::method::tableau::{Dop853, Dopri5, Tableau};
use crate::models::burst::Burst;
use crate::models::control::Aim;
use crate::models::device::Gas;
use crate::models::dynamics::{Drive, Dynamics};
use crate::models::pulse::PieceCoeffs;
use crate::models::segments::Segment;
use crate::observe::loads::{LaneLoads, StepEnds, StepLoads};
use crate::observe::shots::{record_shot, shot_values};
use crate::observe::summary::Summary;
use crate::observe::track::Tracker;
use crate::solve::config::SolveConfig;
use crate::solve::delay::Delayed;
use crate::solve::walk::{fsal_carries, SegmentWalk};

/// Lanes per SIMD group in batches without AVX-512: four f64 fill an AVX2 register
/// (AVX-512 CPUs run eight, see [`solve_rows`]).
pub const LANES: usize = 4;

/// Where the trajectories of a run come from (rows already validated): a model of
/// state size N and a burst per row. A burst is cheap to clone (a tabulated curve is
/// shared), so each lane owns its row's.
pub trait RowSource<const N: usize>: Sync {
    type Model: Dynamics<N>;
    fn row(&self, i: usize) -> (Self::Model, Burst);
}

/// Engine iterations between two calls of a run's `poll` (a few microseconds of work).
const POLL_EVERY: u32 = 64;

/// Where a run writes, indexed by row - range.start: one summary per row, the
/// model's SHOT_VALUES per shot per row, and N values per sample time per row.
pub struct LaneOut<'a> {
    pub summaries: &'a mut [Summary],
    pub shot_angles: &'a mut [f64],
    pub samples: Option<&'a mut [f64]>,
}

/// The scalar state of one lane (its step control is a column of the group's).
struct Lane<M: Dynamics<N>, const N: usize> {
    /// Index into the output slices.
    slot: usize,
    model: M,
    /// The row's burst and where its segment walk stands: memory per lane does not
    /// grow with the burst's length.
    burst: Burst,
    walk: SegmentWalk,
    seg: Segment,
    /// The run's options, with the step capped at the delay under active control.
    opts: Options,
    /// The delayed aim control and its history (passive: nothing kept).
    delayed: Delayed,
    next_shot: usize,
    /// The muzzle exit of shot `next_shot` (s), +inf after the last: read on every
    /// accepted step, so kept rather than recomputed.
    next_exit: f64,
    next_sample: usize,
    tracker: Tracker,
}

impl<M: Dynamics<N>, const N: usize> Lane<M, N> {
    fn idle() -> Self {
        let model = M::default();
        Lane {
            slot: 0,
            tracker: Tracker::new(&model),
            model,
            burst: Burst::default(),
            walk: SegmentWalk::default(),
            seg: Segment {
                t0: 0.0,
                t1: 0.0,
                piece: crate::models::pulse::Piece::Zero,
                jet: false,
                continues: false,
                slot: 0,
            },
            opts: Options::default(),
            delayed: Delayed::default(),
            next_shot: 0,
            next_exit: f64::INFINITY,
            next_sample: 0,
        }
    }

    /// Move on to the next shot's muzzle exit.
    #[inline(always)]
    fn next_shot_done(&mut self) {
        self.next_shot += 1;
        self.next_exit = exit_of(&self.burst, self.next_shot);
    }
}

/// The muzzle exit of shot `k` of `burst` (s), +inf past the last.
#[inline(always)]
fn exit_of(burst: &Burst, k: usize) -> f64 {
    if k < burst.rounds {
        burst.muzzle_exit(k)
    } else {
        f64::INFINITY
    }
}

/// A state per lane as columns: component i of lane l at `[i][l]`.
pub(crate) type Cols<const L: usize, const N: usize> = [[f64; L]; N];

/// The column data of L lanes: which lanes hold a trajectory, their step control,
/// coefficients, force pieces, states and the pair's stage slots.
struct Group<M: Dynamics<N>, T: Tableau, const L: usize, const N: usize> {
    active: [bool; L],
    ctl: LaneControl<L>,
    coef: M::Lanes<L>,
    piece: PieceCoeffs<F<L>>,
    y: Cols<L, N>,
    k: T::Stages<Cols<L, N>>,
}

/// One lane's state gathered from columns.
#[inline(always)]
pub(crate) fn lane_state<const L: usize, const N: usize>(c: &Cols<L, N>, l: usize) -> SVector<f64, N> {
    let mut v = [0.0; N];
    for i in 0..N {
        v[i] = c[i][l];
    }
    SVector::from(v)
}

/// One lane's state scattered into columns.
#[inline(always)]
pub(crate) fn set_lane<const L: usize, const N: usize>(c: &mut Cols<L, N>, l: usize, v: &SVector<f64, N>) {
    for i in 0..N {
        c[i][l] = v[i];
    }
}

struct Engine<'r, 'o, const L: usize, const N: usize, T: Tableau, R: RowSource<N> + ?Sized, O, P> {
    rows: &'r R,
    cfg: SolveConfig,
    t_eval: &'r [f64],
    out: LaneOut<'o>,
    first_row: usize,
    rounds: usize,
    on_step: O,
    poll: P,
    lanes: [Lane<R::Model, N>; L],
    g: Group<R::Model, T, L, N>,
}

impl<
        const L: usize,
        const N: usize,
        T: Tableau,
        R: RowSource<N> + ?Sized,
        O: FnMut(usize, f64, &SVector<f64, N>),
        P: FnMut() -> bool,
    > Engine<'_, '_, L, N, T, R, O, P>
{
    /// Values recorded per shot.
    const W: usize = shot_values(<R::Model as Dynamics<N>>::DOF);

    /// One lane's RHS alone (segment restarts): the model's scalar kernel, the same
    /// arithmetic as the columns.
    #[inline(always)]
    fn rhs_one(&self, l: usize, t: f64, y: &SVector<f64, N>) -> SVector<f64, N> {
        self.rhs_with_gas(l, self.g.piece.lane(l).gas(t), t, y)
    }

    /// [`Self::rhs_one`] with the gas at t already at hand.
    #[inline(always)]
    fn rhs_with_gas(&self, l: usize, gas: Gas, t: f64, y: &SVector<f64, N>) -> SVector<f64, N> {
        let lane = &self.lanes[l];
        lane.model.rhs(Drive { gas, aim: lane.delayed.aim(t) }, y)
    }

    fn start_row(&mut self, l: usize, row: usize) {
        let (model, burst) = self.rows.row(row);
        model.set_lane(&mut self.g.coef, l);
        let slot = row - self.first_row;
        let y0 = model.initial_state();
        set_lane(&mut self.g.y, l, &y0);
        let lane = &mut self.lanes[l];
        // The history's allocation is kept from the lane's earlier rows.
        let mut delayed = std::mem::take(&mut lane.delayed);
        delayed.start(&model, T::DENSE_COEFFS);
        let opts = delayed.options(&self.cfg.opts);
        self.g.active[l] = true;
        self.g.ctl.reset(l, opts.h_max);
        *lane = Lane {
            slot,
            model,
            burst,
            walk: delayed.walk(),
            seg: lane.seg,
            opts,
            delayed,
            next_shot: 0,
            next_exit: f64::INFINITY,
            next_sample: 0,
            tracker: Tracker::new(&model),
        };
        lane.next_exit = exit_of(&lane.burst, 0);
        let w = Self::W;
        let shots = &mut self.out.shot_angles[slot * self.rounds * w..(slot + 1) * self.rounds * w];
        shots.fill(f64::NAN);
        while lane.next_exit <= 0.0 {
            let v0 = lane.burst.muzzle_velocity;
            record_shot(&model, &y0, v0, &mut shots[lane.next_shot * w..(lane.next_shot + 1) * w]);
            lane.next_shot_done();
        }
        let n_t = self.t_eval.len();
        if let Some(samples) = self.out.samples.as_deref_mut() {
            let s = &mut samples[slot * n_t * N..(slot + 1) * n_t * N];
            s.fill(f64::NAN);
            while lane.next_sample < n_t && self.t_eval[lane.next_sample] <= 0.0 {
                s[N * lane.next_sample..N * lane.next_sample + N].copy_from_slice(y0.as_slice());
                lane.next_sample += 1;
            }
        }
        let first = lane.walk.next(&lane.burst, self.cfg.t_end).expect("t_end > 0: at least one segment");
        lane.seg = first;
        self.begin_segment(l, None);
    }

    /// Restart lane l on its current segment: f at the segment start with the new
    /// force piece (or the FSAL stage of the step that ended the last segment, taken at
    /// `fsal_time`, where the drive is the same there: `walk::fsal_carries`), then
    /// Hairer's initial step (as the scalar integrator does).
    fn begin_segment(&mut self, l: usize, fsal_time: Option<f64>) {
        let seg = self.lanes[l].seg;
        let piece = seg.coeffs(&self.lanes[l].burst.device);
        let lane = &self.lanes[l];
        let gas = piece.gas(seg.t0);
        let carried =
            fsal_time.is_some_and(|t| fsal_carries(&self.g.piece.lane(l), t, || gas, lane.delayed.is_active()));
        self.g.piece.set_lane(l, &piece);
        let y = lane_state(&self.g.y, l);
        let f0 = if carried {
            lane_state(&self.g.k.as_ref()[0], l)
        } else {
            let f0 = self.rhs_with_gas(l, gas, seg.t0, &y);
            set_lane(&mut self.g.k.as_mut()[0], l, &f0);
            f0
        };
        let opts = self.lanes[l].opts;
        let span = seg.t1 - seg.t0;
        // As the scalar integrator: the walk's start step, clamped, or else an estimate.
        let (h, nfev) = match self.lanes[l].walk.start_step(&seg, self.g.ctl.proposed(l)) {
            Some(h) => (h.min(span).min(opts.h_max), 1),
            None => {
                let h = initial_step::<T, N, _>(
                    &opts,
                    &mut |t, y: &SVector<f64, N>| self.rhs_one(l, t, y),
                    seg.t0,
                    &y,
                    &f0,
                    span,
                );
                (h, 2)
            }
        };
        self.g.ctl.add_lane_evaluations(l, nfev - u64::from(carried));
        self.g.ctl.begin_segment(l, seg.t0, seg.t1, h);
    }

    fn finish(&mut self, l: usize, status: Status) {
        let lane = &mut self.lanes[l];
        self.g.active[l] = false;
        let stats = Stats { nhistory: lane.delayed.peak(), ..self.g.ctl.stats(l) };
        lane.delayed.stop();
        let summary = if status == Status::Success {
            let y_end = lane_state(&self.g.y, l);
            lane.tracker.summary(&lane.model, &y_end, stats, self.cfg.t_end)
        } else {
            Summary::failed(status, self.g.ctl.t[l], stats)
        };
        self.out.summaries[lane.slot] = summary;
    }

    /// Outputs gathered on an accepted step of lane l (the tracker, shots,
    /// samples). The dense output (lane l's stages) is gathered only when needed.
    #[inline(always)]
    fn observe(&mut self, l: usize, t_new: f64, y_old: &SVector<f64, N>, y_new: &SVector<f64, N>, loads: &StepLoads) {
        let t_old = self.g.ctl.t[l];
        let lane = &mut self.lanes[l];
        let shot = lane.next_exit <= t_new;
        let sample = lane.next_sample < self.t_eval.len() && self.t_eval[lane.next_sample] <= t_new;
        let ends = StepEnds { t_old, t_new, y_old, y_new, loads };
        let dense_tracking = lane.tracker.track::<R::Model, N>(&ends);
        if dense_tracking || shot || sample || (lane.delayed.is_active() && T::DENSE_EXTRA > 0) {
            self.observe_dense(l, t_new, y_old, y_new, dense_tracking);
        } else if lane.delayed.is_active() {
            // Only the history needs this step's dense output: its few components from the
            // stage columns, the arithmetic of the whole dense output on them.
            let (h, k) = (t_new - t_old, self.g.k.as_ref());
            lane.delayed.record_with(t_old, t_new, |i, out| {
                let r = T::dense_component(h, y_old[i], y_new[i], |j| k[j][i][l]).expect("a pair without extra stages");
                out[0] = y_old[i];
                let n = out.len() - 1;
                out[1..].copy_from_slice(&r[..n]);
            });
        }
        (self.on_step)(self.lanes[l].slot + self.first_row, t_new, y_new);
    }

    #[inline(never)]
    fn observe_dense(
        &mut self,
        l: usize,
        t_new: f64,
        y_old: &SVector<f64, N>,
        y_new: &SVector<f64, N>,
        dense_tracking: bool,
    ) {
        let mut k = T::stages(SVector::<f64, N>::zeros());
        for (kj, col) in k.as_mut().iter_mut().zip(self.g.k.as_ref()) {
            *kj = lane_state(col, l);
        }
        let (lane, piece) = (&self.lanes[l], self.g.piece.lane(l));
        let step = Step::new::<T>(self.g.ctl.t[l], t_new, y_old, y_new, k.as_ref(), |t, y| {
            lane.model.rhs(Drive { gas: piece.gas(t), aim: lane.delayed.aim(t) }, y)
        });
        let lane = &mut self.lanes[l];
        self.g.ctl.add_lane_evaluations(l, T::DENSE_EXTRA);
        lane.delayed.record(&step);
        if dense_tracking {
            lane.tracker.track_dense::<R::Model, N>(&step);
        }
        let (slot, w) = (lane.slot, Self::W);
        while lane.next_exit <= t_new {
            let at = (slot * self.rounds + lane.next_shot) * w;
            let y = step.eval(lane.next_exit);
            record_shot(&lane.model, &y, lane.burst.muzzle_velocity, &mut self.out.shot_angles[at..at + w]);
            lane.next_shot_done();
        }
        let n_t = self.t_eval.len();
        if let Some(samples) = self.out.samples.as_deref_mut() {
            while lane.next_sample < n_t && self.t_eval[lane.next_sample] <= t_new {
                let ys = step.eval(self.t_eval[lane.next_sample]);
                let at = (slot * n_t + lane.next_sample) * N;
                samples[at..at + N].copy_from_slice(ys.as_slice());
                lane.next_sample += 1;
            }
        }
    }

    /// Solve rows `range`; false if `poll` asked to stop first (outputs incomplete).
    /// One iteration is one attempted step of every lane, in four named steps: refill the
    /// idle lanes, the delayed lanes' aim torques, the vector part (stages, solution and
    /// error ratio), and each lane's judgement and what follows it.
    #[inline(always)]
    fn run(&mut self, range: Range<usize>) -> bool {
        let opts = self.cfg.opts;
        let mut next_row = range.start;
        let mut until_poll = POLL_EVERY;
        loop {
            until_poll -= 1;
            if until_poll == 0 {
                until_poll = POLL_EVERY;
                if !(self.poll)() {
                    return false;
                }
            }
            let go = self.refill(&mut next_row, range.end);
            if bits_of(&go) == 0 {
                return true;
            }
            // Every slot's time in every lane.
            let (tv, hv) = (self.g.ctl.t, self.g.ctl.h);
            let mut stage_t = T::stages([0.0; L]);
            for s in 1..T::S {
                for l in 0..L {
                    stage_t.as_mut()[s][l] = T::stage_time(s, tv[l], hv[l]);
                }
            }
            let aim_cols = self.aim_columns(&go, stage_t.as_ref());
            let (y_new, err) = self.attempt(stage_t.as_ref(), aim_cols.as_ref(), &hv, &opts);
            self.judge(&go, &y_new, &err, &hv);
        }
    }

    /// Start rows in the idle lanes and check every lane before its attempt; the lanes
    /// that attempt a step.
    #[inline(always)]
    fn refill(&mut self, next_row: &mut usize, end: usize) -> [bool; L] {
        self.start_idle(next_row, end);
        let attempt = self.g.ctl.before_attempt(&self.g.active, self.cfg.opts.max_steps);
        if attempt.max_steps | attempt.underflow == 0 {
            return attempt.go;
        }
        self.refill_failed(attempt, next_row, end)
    }

    /// Rows started in the idle lanes.
    #[inline(always)]
    fn start_idle(&mut self, next_row: &mut usize, end: usize) {
        for l in 0..L {
            if !self.g.active[l] && *next_row < end {
                self.start_row(l, *next_row);
                *next_row += 1;
            }
        }
    }

    /// After a check that some lanes failed (rare): end them, refill their lanes and check
    /// only the new rows (a lane checked twice would count its attempt twice), until none
    /// fails. The lanes that attempt a step.
    #[cold]
    fn refill_failed(&mut self, mut attempt: Attempt<L>, next_row: &mut usize, end: usize) -> [bool; L] {
        let mut go = attempt.go;
        loop {
            for (l, status) in attempt.failures() {
                self.finish(l, status);
            }
            let before = self.g.active;
            self.start_idle(next_row, end);
            let started: [bool; L] = std::array::from_fn(|l| self.g.active[l] & !before[l]);
            attempt = self.g.ctl.before_attempt(&started, self.cfg.opts.max_steps);
            for l in 0..L {
                go[l] |= attempt.go[l];
            }
            if attempt.max_steps | attempt.underflow == 0 {
                return go;
            }
        }
    }

    /// The delayed lanes' aim torques (pitch, yaw) at every stage of this attempt, lane by
    /// lane (scalar lookups in each lane's history); -0.0 for the passive lanes.
    #[inline(always)]
    fn aim_columns(&self, go: &[bool; L], stage_t: &[[f64; L]]) -> T::Stages<[[f64; L]; 2]> {
        let mut aim_cols = T::stages([[-0.0; L]; 2]);
        if !(0..L).any(|l| go[l] && self.lanes[l].delayed.is_active()) {
            return aim_cols;
        }
        let cols = aim_cols.as_mut();
        for l in 0..L {
            let lane = &self.lanes[l];
            if go[l] && lane.delayed.is_active() {
                for s in 1..T::S {
                    // Stages at the same node (c = 1 twice) share their torque.
                    let a = if T::C[s] == T::C[s - 1] {
                        Aim { pitch: cols[s - 1][0][l], yaw: cols[s - 1][1][l] }
                    } else {
                        lane.delayed.aim(stage_t[s][l])
                    };
                    cols[s][0][l] = a.pitch;
                    cols[s][1][l] = a.yaw;
                }
            }
        }
        aim_cols
    }

    /// The vector part: the new stages, the propagated solution and each lane's error ratio
    /// (`rk::error_ratio`'s terms, summed per lane).
    #[inline(always)]
    fn attempt(
        &mut self,
        stage_t: &[[f64; L]],
        aim_cols: &[[[f64; L]; 2]],
        hv: &[f64; L],
        opts: &Options,
    ) -> (Cols<L, N>, [f64; L]) {
        let g = &mut self.g;
        let k = g.k.as_mut();
        for s in 1..T::S {
            let ys = stage_input::<T, _>(&g.y, k, s, hv);
            let aim = Aim { pitch: F(aim_cols[s][0]), yaw: F(aim_cols[s][1]) };
            let drive = Drive { gas: g.piece.gas(F(stage_t[s])), aim };
            k[s] = <R::Model as Dynamics<N>>::rhs_lanes(&g.coef, drive, &ys);
        }
        let y_new = solution::<T, _>(&g.y, k, hv);
        let err = error_ratios::<T, L, N>(k, &g.y, &y_new, hv, opts);
        (y_new, err)
    }

    /// The step control of every lane at once (the controller's ln and exps, accept or
    /// reject and the next step, as selects over the lanes); then, lane by lane, the
    /// accepted steps' checks and observers, the moved lanes' new state and FSAL slot, and
    /// the lanes at their segment's end on to the next segment, or finished.
    #[inline(always)]
    fn judge(&mut self, go: &[bool; L], y_new: &Cols<L, N>, err: &[f64; L], hv: &[f64; L]) {
        let last = T::S - 1;
        // The steps' load quantities, for every lane at once (an accepted step adds its share).
        let loads = LaneLoads::of::<R::Model, N>(
            &self.g.coef,
            hv,
            [&self.g.y, y_new],
            [&self.g.k.as_ref()[0], &self.g.k.as_ref()[last]],
        );
        let ctl = &mut self.g.ctl;
        ctl.add_evaluations(go, last as u64);
        let fac = Factors::of::<T>(err, ctl.ln_facold());
        let ends = ctl.ends_segment();
        let (accepted, t_new) = ctl.judge::<T>(err, &fac, go);
        let mut moved = accepted;
        for l in lanes_of(bits_of(&accepted)) {
            let yn = lane_state(y_new, l);
            let status = if !yn.iter().all(|v| v.is_finite()) {
                Status::NonFiniteState
            } else if self.lanes[l].delayed.lost(&yn) {
                Status::ClosedLoopUnstable
            } else {
                let yo = lane_state(&self.g.y, l);
                self.observe(l, t_new[l], &yo, &yn, &loads.lane(l));
                continue;
            };
            moved[l] = false;
            self.finish(l, status);
        }
        // The moved lanes take their new state and FSAL slot (a blend over the columns).
        let g = &mut self.g;
        let k = g.k.as_mut();
        for c in 0..N {
            for l in 0..L {
                g.y[c][l] = if moved[l] { y_new[c][l] } else { g.y[c][l] };
                k[0][c][l] = if moved[l] { k[last][c][l] } else { k[0][c][l] };
            }
        }
        // The FSAL stages' times (t + h: a segment's last step can end an ulp off it).
        let t_fsal: [f64; L] = std::array::from_fn(|l| T::stage_time(last, g.ctl.t[l], hv[l]));
        g.ctl.advance(&moved, &t_new);
        for l in lanes_of(bits_of(&moved) & ends) {
            let lane = &mut self.lanes[l];
            let (h_first, rejected) = self.g.ctl.first_step(l);
            lane.walk.learn(&lane.seg, h_first, rejected);
            match lane.walk.next(&lane.burst, self.cfg.t_end) {
                Some(seg) => {
                    lane.seg = seg;
                    self.begin_segment(l, Some(t_fsal[l]));
                }
                None => self.finish(l, Status::Success),
            }
        }
    }
}

/// One run of the engine: rows `range` of `rows`, written to `out` (indexed by
/// row - range.start); `on_step(row, t, y)` sees every accepted step, and `poll()`
/// is asked every few microseconds of work whether to go on (false stops the run).
pub struct Run<'a, const N: usize, R: RowSource<N> + ?Sized, O, P> {
    pub rows: &'a R,
    pub range: Range<usize>,
    pub cfg: &'a SolveConfig,
    /// Sorted sample times (s), empty for none.
    pub t_eval: &'a [f64],
    pub rounds: usize,
    pub out: LaneOut<'a>,
    pub on_step: O,
    pub poll: P,
}

/// The engine with L lanes on the compile-time target's instructions (no CPU
/// dispatch), with the pair the run's options name. Returns false if the run's
/// `poll` stopped it.
#[inline(always)]
pub fn run_engine<
    const L: usize,
    const N: usize,
    R: RowSource<N> + ?Sized,
    O: FnMut(usize, f64, &SVector<f64, N>),
    P: FnMut() -> bool,
>(
    run: Run<'_, N, R, O, P>,
) -> bool {
    match run.cfg.opts.method {
        Method::Dopri5 => run_pair::<L, N, Dopri5, R, O, P>(run),
        Method::Dop853 => run_pair::<L, N, Dop853, R, O, P>(run),
    }
}

#[inline(always)]
fn run_pair<
    const L: usize,
    const N: usize,
    T: Tableau,
    R: RowSource<N> + ?Sized,
    O: FnMut(usize, f64, &SVector<f64, N>),
    P: FnMut() -> bool,
>(
    run: Run<'_, N, R, O, P>,
) -> bool {
    let mut engine = Engine::<L, N, T, R, O, P> {
        rows: run.rows,
        cfg: *run.cfg,
        t_eval: run.t_eval,
        out: run.out,
        first_row: run.range.start,
        rounds: run.rounds,
        on_step: run.on_step,
        poll: run.poll,
        lanes: std::array::from_fn(|_| Lane::idle()),
        g: Group {
            coef: <R::Model as Dynamics<N>>::zero_lanes(),
            piece: PieceCoeffs::zeros(),
            active: [false; L],
            ctl: LaneControl::default(),
            y: [[0.0; L]; N],
            k: T::stages([[0.0; L]; N]),
        },
    };
    engine.run(run.range)
}

/// Solve a run with as many lanes as the CPU's vectors hold: 8 with AVX-512, 4 with
/// AVX2 (or on other CPUs, portable code).
pub fn solve_rows<
    const N: usize,
    R: RowSource<N> + ?Sized,
    O: FnMut(usize, f64, &SVector<f64, N>),
    P: FnMut() -> bool,
>(
    run: Run<'_, N, R, O, P>,
) -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx512f") {
            // SAFETY: the CPU supports AVX-512F, checked just above.
            return unsafe { solve_rows_avx512(run) };
        }
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU supports AVX2, checked just above.
            return unsafe { solve_rows_avx2(run) };
        }
    }
    run_engine::<LANES, N, R, O, P>(run)
}

/// An entry point compiled with a CPU feature enabled, around the generic engine
/// with L lanes; callers check the feature at run time first.
macro_rules! feature_entry {
    ($name:ident, $feature:literal, $lanes:literal) => {
        #[cfg(target_arch = "x86_64")]
        #[target_feature(enable = $feature)]
        unsafe fn $name<
            const N: usize,
            R: RowSource<N> + ?Sized,
            O: FnMut(usize, f64, &SVector<f64, N>),
            P: FnMut() -> bool,
        >(
            run: Run<'_, N, R, O, P>,
        ) -> bool {
            run_engine::<$lanes, N, R, O, P>(run)
        }
    };
}

feature_entry!(solve_rows_avx2, "avx2", 4);
feature_entry!(solve_rows_avx512, "avx512f", 8);
feature_entry!(solve_rows_single_avx2, "avx2", 1);

/// Solve a run one row at a time (one lane): for single trajectories that keep every
/// step. On AVX2 CPUs it runs with AVX2 enabled too: not for vectors, but so that
/// floor() in the sin/cos reduction is one instruction (SSE4.1), not a libm call.
pub fn solve_rows_single<
    const N: usize,
    R: RowSource<N> + ?Sized,
    O: FnMut(usize, f64, &SVector<f64, N>),
    P: FnMut() -> bool,
>(
    run: Run<'_, N, R, O, P>,
) -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU supports AVX2, checked just above.
            return unsafe { solve_rows_single_avx2(run) };
        }
    }
    run_engine::<1, N, R, O, P>(run)
}
