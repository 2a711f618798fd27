//! Cycling trajectories L at a time (`crate::solve::cycle`), on the lane engine's attempt
//! loop: one step control for the L lanes in columns ([`LaneControl`], the fixed-rate
//! engine's, `crate::solve::lanes`), the states and stages in columns, and the stage,
//! solution and error sums over all lanes at once (`crate::method::combine`). What depends
//! on a trajectory's own history runs per lane, with the scalar path's pieces: its segments'
//! two passes and events (`crate::solve::cycle_pass`), the stage inputs and the recorder.
//! The stages' right-hand sides run side by side
//! ([`crate::solve::cycle_rhs::full_rhs_lanes`]). Each lane's bits are those of its
//! trajectory alone on the scalar reference (`Cycle::run`, on `rk::Solver`, the same step
//! control with one lane), so a row's results do not depend on its neighbours, on L or on
//! the CPU.

use std::ops::ControlFlow;

use nalgebra::SVector;

use crate::method::combine::{solution, stage_input};
use crate::method::rk::{error_ratios, start_lane, Options, Status, Step};
use crate::method::simd::F;
use crate::method::stepcontrol::{bits_of, lanes_of, Factors, LaneControl};
use crate::method::tableau::Tableau;
use crate::models::carrier::Host;
use crate::models::control::Aim;
use crate::models::device::Gas;
use crate::models::dynamics::Drive;
use crate::observe::cycle::CycleReport;
use crate::observe::summary::Summary;
use crate::solve::cycle::{Cycle, CycleInput, CycleOut, Forcing};
use crate::solve::cycle_pass::Pass;
use crate::solve::cycle_record::Record;
use crate::solve::cycle_rhs::{full_rhs_lanes, StageInputs};
use crate::solve::lanes::{lane_state, set_lane, Cols};

/// Lanes per group: four fill an AVX2 register, and on AVX-512 four beat eight (the
/// carrier's system in eight lanes spills registers; docs/performance.md).
pub const CYCLE_LANES: usize = 4;

/// The columns of L lanes: their step control, states and the pair's stage slots.
struct Group<T: Tableau, const L: usize, const NF: usize> {
    ctl: LaneControl<L>,
    y: Cols<L, NF>,
    k: T::Stages<Cols<L, NF>>,
}

/// One lane's trajectory and where its integration stands (its state and stages are the
/// group's columns).
struct Walk<'a, M: Host<N>, const N: usize, const NF: usize> {
    /// Index of its row (into the outputs).
    row: usize,
    cycle: Cycle<'a, M, N, NF>,
    rec: Record<'a, M, N, NF>,
    /// Its integrator's options (the step capped at the delay under active control).
    opts: Options,
    /// The current segment's start (s) and forcing, and its pass; `in_pass` while the
    /// integrator is inside the pass.
    t: f64,
    forcing: Forcing,
    pass: Pass<NF>,
    in_pass: bool,
}

type Results = Box<(Summary, CycleReport)>;

impl<'a, M: Host<N>, const N: usize, const NF: usize> Walk<'a, M, N, NF> {
    /// Row `row`'s trajectory in lane `l` of `g`, at its start.
    fn new<T: Tableau, const L: usize>(
        row: usize,
        input: &'a CycleInput<'a, M>,
        out: CycleOut<'a>,
        g: &mut Group<T, L, NF>,
        l: usize,
    ) -> Self {
        let mut cycle = Cycle::new(input);
        let (opts, y, rec) = cycle.begin::<T>(out);
        g.ctl.reset(l, opts.h_max);
        set_lane(&mut g.y, l, &y);
        let forcing = cycle.forcing(0.0);
        let pass = Pass {
            detect: true,
            start: 0.0,
            end: 0.0,
            h0: None,
            phase: cycle.phase,
            f_prev: SVector::zeros(),
            found: None,
            learn: false,
        };
        Walk { row, cycle, rec, opts, t: 0.0, forcing, pass, in_pass: false }
    }

    /// On into a pass, through the segments' starts and the passes' ends that come first
    /// (what `Cycle::run` and `Cycle::segment` do between the integrator's steps): `None`
    /// once inside one, else the trajectory's results.
    fn next<T: Tableau, const L: usize>(&mut self, g: &mut Group<T, L, NF>, l: usize) -> Option<Results> {
        if self.in_pass {
            return None;
        }
        let mut y = lane_state(&g.y, l);
        loop {
            if self.cycle.over(self.t) {
                return Some(Box::new(self.cycle.finish(g.ctl.stats(l), &mut self.rec, self.t, &y)));
            }
            self.forcing = self.cycle.forcing(self.t);
            self.cycle.restart(&mut self.rec, self.t, &mut y, &self.forcing);
            self.pass = self.cycle.first_pass(&self.forcing, self.t, &y);
            if self.start_pass(g, l, &mut y) {
                set_lane(&mut g.y, l, &y);
                return None;
            }
        }
    }

    /// Start the step control of lane `l` on the current pass from state `y`
    /// ([`start_lane`], as the scalar reference starts it): true inside it; an empty pass
    /// ends at once, and false if that ends the segment.
    fn start_pass<T: Tableau, const L: usize>(
        &mut self,
        g: &mut Group<T, L, NF>,
        l: usize,
        y: &mut SVector<f64, NF>,
    ) -> bool {
        loop {
            let Pass { start, end, h0, phase, .. } = self.pass;
            if end - start > 0.0 {
                let (cycle, forcing) = (&self.cycle, &self.forcing);
                let mut f = |tt: f64, yy: &SVector<f64, NF>| cycle.deriv(phase, forcing, tt, yy);
                let carried = cycle.carry(&self.pass).map(|fsal| fsal.f);
                let k0 = start_lane::<T, NF, L, _>(&mut g.ctl, l, &self.opts, &mut f, (start, end), y, carried, h0);
                set_lane(&mut g.k.as_mut()[0], l, &k0);
                self.in_pass = true;
                return true;
            }
            // An empty pass: it ends where it starts.
            if !self.pass_over(start, y) {
                return false;
            }
        }
    }

    /// The pass ended at `reached` (s), state `y`: true if a retake follows (to be started),
    /// else the segment is over and the next begins at the next `next`.
    fn pass_over(&mut self, reached: f64, y: &mut SVector<f64, NF>) -> bool {
        self.in_pass = false;
        match self.cycle.pass_over(&mut self.pass, reached, y, &mut self.rec) {
            None => true,
            Some(t) => {
                self.t = t;
                false
            }
        }
    }

    /// The pass of lane `l` ended at `reached` (s): on to what follows, its state in the
    /// columns before and after.
    fn pass_ended<T: Tableau, const L: usize>(&mut self, g: &mut Group<T, L, NF>, l: usize, reached: f64) {
        let mut y = lane_state(&g.y, l);
        if self.pass_over(reached, &mut y) {
            self.start_pass(g, l, &mut y);
        }
        set_lane(&mut g.y, l, &y);
    }

    /// The stage inputs and drive at stage time `ts` (s), stage state `ys`.
    fn stage(&self, ts: f64, ys: &SVector<f64, NF>) -> (StageInputs, Gas, Aim) {
        let c = &self.cycle;
        let inputs = c.stage_inputs(self.pass.phase, c.dir, &self.forcing, ts, ys);
        (inputs, self.forcing.gas.gas(ts), c.aim(ts))
    }

    /// Lane `l`'s accepted step from `t` to `t_new` (s), from state `y_old` to `y_new`
    /// (stages in the columns of `g`): the pass's observers (events, the recorder, the
    /// delayed control's history). `Break` as `Solver::judge_attempt`'s observer.
    fn observe<T: Tableau, const L: usize>(
        &mut self,
        g: &mut Group<T, L, NF>,
        l: usize,
        (t, t_new): (f64, f64),
        y_old: &SVector<f64, NF>,
        y_new: &SVector<f64, NF>,
    ) -> ControlFlow<Status> {
        let mut k = T::stages(SVector::<f64, NF>::zeros());
        for (kj, col) in k.as_mut().iter_mut().zip(g.k.as_ref()) {
            *kj = lane_state(col, l);
        }
        let (cycle, forcing, phase) = (&self.cycle, &self.forcing, self.pass.phase);
        let step = Step::new::<T>(t, t_new, y_old, y_new, k.as_ref(), |tt, yy| cycle.deriv(phase, forcing, tt, yy));
        let flow = self.cycle.on_step(&mut self.pass, &self.forcing, &step, &mut self.rec);
        if flow.is_continue() {
            g.ctl.add_lane_evaluations(l, T::DENSE_EXTRA);
        }
        flow
    }
}

/// Solve the cycling trajectories of `inputs` (validated; one configuration), their outputs
/// in `outs`, L at a time; `results[i]` gets row i's summary and report. `stop()` is asked
/// between rows. One iteration is one attempted step of every lane: each lane on into a
/// pass (refilled from the next row when its row is over), the checks before the attempt,
/// the stages, and the judgement.
#[inline(always)]
pub fn walk_rows<M: Host<N>, T: Tableau, const N: usize, const NF: usize, const L: usize>(
    inputs: &[CycleInput<'_, M>],
    outs: Vec<CycleOut<'_>>,
    results: &mut [(Summary, CycleReport)],
    stop: &dyn Fn() -> bool,
) {
    let Some(first) = inputs.first() else { return };
    let opts = first.cfg.opts;
    let mut outs = outs.into_iter();
    let mut next_row = 0;
    let mut lanes: [Option<Walk<'_, M, N, NF>>; L] = std::array::from_fn(|_| None);
    let mut g = Group::<T, L, NF> { ctl: LaneControl::default(), y: [[0.0; L]; NF], k: T::stages([[0.0; L]; NF]) };
    let mut coef = M::zero_lanes::<L>();
    loop {
        // Every lane on into a pass and past the checks before its attempt (a lane that
        // cannot step ends, and its refill is checked in turn).
        let mut go = [false; L];
        loop {
            for l in (0..L).filter(|&l| !go[l]) {
                loop {
                    if lanes[l].is_none() {
                        if next_row == inputs.len() || stop() {
                            break;
                        }
                        let out = outs.next().expect("an output per row");
                        inputs[next_row].model.set_lane(&mut coef, l);
                        lanes[l] = Some(Walk::new(next_row, &inputs[next_row], out, &mut g, l));
                        next_row += 1;
                    }
                    let walk = lanes[l].as_mut().expect("a lane just filled");
                    match walk.next(&mut g, l) {
                        None => break,
                        Some(r) => {
                            results[walk.row] = *r;
                            lanes[l] = None;
                        }
                    }
                }
            }
            let pending: [bool; L] = std::array::from_fn(|l| !go[l] && lanes[l].is_some());
            let attempt = g.ctl.before_attempt(&pending, opts.max_steps);
            for l in 0..L {
                go[l] |= attempt.go[l];
            }
            if attempt.max_steps | attempt.underflow == 0 {
                break;
            }
            for (l, status) in attempt.failures() {
                let walk = lanes[l].take().expect("a failing lane is a walk");
                results[walk.row] = walk.cycle.failed(g.ctl.stats(l), status, g.ctl.t[l]);
            }
        }
        let Some(first) = lanes.iter().position(Option::is_some) else { return };
        stages::<M, T, N, NF, L>(&lanes, &mut g, first, &coef);
        judge::<M, T, N, NF, L>(&mut lanes, &mut g, &go, &opts, results);
    }
}

/// The stages 1..S of every lane's attempt, their right-hand sides on lanes (idle lanes
/// copy lane `first`'s inputs; their results are not used).
#[inline(always)]
fn stages<M: Host<N>, T: Tableau, const N: usize, const NF: usize, const L: usize>(
    lanes: &[Option<Walk<'_, M, N, NF>>; L],
    g: &mut Group<T, L, NF>,
    first: usize,
    coef: &M::Lanes<L>,
) {
    let (tv, hv) = (g.ctl.t, g.ctl.h);
    let models: [&M; L] = std::array::from_fn(|l| {
        let src = if lanes[l].is_some() { l } else { first };
        lanes[src].as_ref().expect("an active lane").cycle.input.model
    });
    for s in 1..T::S {
        let mut y = stage_input::<T, _>(&g.y, g.k.as_ref(), s, &hv);
        let mut axial = [0.0; L];
        let (mut normal_v, mut normal_h, mut pitch, mut yaw) = ([0.0; L], [0.0; L], [-0.0; L], [-0.0; L]);
        let mut inputs: [Option<StageInputs>; L] = [None; L];
        for l in 0..L {
            let Some(walk) = lanes[l].as_ref() else { continue };
            let (inp, gas, aim) = walk.stage(T::stage_time(s, tv[l], hv[l]), &lane_state(&y, l));
            (axial[l], normal_v[l], normal_h[l]) = (gas.axial, gas.normal_v, gas.normal_h);
            (pitch[l], yaw[l]) = (aim.pitch, aim.yaw);
            inputs[l] = Some(inp);
        }
        // Idle lanes take lane `first`'s numbers (computed once).
        for l in (0..L).filter(|&l| lanes[l].is_none()) {
            for col in y.iter_mut() {
                col[l] = col[first];
            }
            (axial[l], normal_v[l], normal_h[l]) = (axial[first], normal_v[first], normal_h[first]);
            (pitch[l], yaw[l]) = (pitch[first], yaw[first]);
            inputs[l] = inputs[first];
        }
        let inputs: [StageInputs; L] = std::array::from_fn(|l| inputs[l].expect("every lane's inputs"));
        let gas = Gas { axial: F(axial), normal_v: F(normal_v), normal_h: F(normal_h) };
        let drive = Drive { gas, aim: Aim { pitch: F(pitch), yaw: F(yaw) } };
        g.k.as_mut()[s] = full_rhs_lanes::<M, N, NF, L>(&models, coef, drive, &y, &inputs);
    }
}

/// The attempts of the lanes of `go` judged, as `Solver::judge_attempt` judges one: the
/// solution and error ratios and the step control over all lanes at once; then, lane by
/// lane, each accepted step's checks and observers; the moved lanes' new states and FSAL
/// slots (a blend over the columns); and the lanes whose pass ended on to what follows.
#[inline(always)]
fn judge<M: Host<N>, T: Tableau, const N: usize, const NF: usize, const L: usize>(
    lanes: &mut [Option<Walk<'_, M, N, NF>>; L],
    g: &mut Group<T, L, NF>,
    go: &[bool; L],
    opts: &Options,
    results: &mut [(Summary, CycleReport)],
) {
    let last = T::S - 1;
    let (tv, hv) = (g.ctl.t, g.ctl.h);
    let y_new = solution::<T, _>(&g.y, g.k.as_ref(), &hv);
    let err = error_ratios::<T, L, NF>(g.k.as_ref(), &g.y, &y_new, &hv, opts);
    g.ctl.add_evaluations(go, last as u64);
    let fac = Factors::of::<T>(&err, g.ctl.ln_facold());
    let ends = g.ctl.ends_segment();
    let (accepted, t_new) = g.ctl.judge::<T>(&err, &fac, go);
    let mut moved = accepted;
    // Lanes whose pass ends at the step's start (an event found in it), with the time.
    let mut stopped = [None; L];
    for l in lanes_of(bits_of(&accepted)) {
        let walk = lanes[l].as_mut().expect("an accepted lane is a walk");
        let yn = lane_state(&y_new, l);
        let status = if !yn.iter().all(|v| v.is_finite()) {
            Status::NonFiniteState
        } else {
            match walk.observe(g, l, (tv[l], t_new[l]), &lane_state(&g.y, l), &yn) {
                ControlFlow::Continue(()) => continue,
                ControlFlow::Break(status) => status,
            }
        };
        moved[l] = false;
        if status == Status::Success {
            stopped[l] = Some(tv[l]);
        } else {
            results[walk.row] = walk.cycle.failed(g.ctl.stats(l), status, tv[l]);
            lanes[l] = None;
        }
    }
    let k = g.k.as_mut();
    for c in 0..NF {
        for l in 0..L {
            g.y[c][l] = if moved[l] { y_new[c][l] } else { g.y[c][l] };
            k[0][c][l] = if moved[l] { k[last][c][l] } else { k[0][c][l] };
        }
    }
    g.ctl.advance(&moved, &t_new);
    let ended = bits_of(&moved) & ends;
    for l in 0..L {
        let reached = if ended >> l & 1 == 1 { Some(t_new[l]) } else { stopped[l] };
        if let (Some(reached), Some(walk)) = (reached, lanes[l].as_mut()) {
            walk.pass_ended(g, l, reached);
        }
    }
}
/// [`walk_rows`] with the pair the options name, compiled for the CPU's widest vectors
/// (AVX-512 or AVX2, on [`CYCLE_LANES`] lanes each, one for a single row; else the build's
/// baseline).
pub fn solve_cycle_rows<M: Host<N>, const N: usize, const NF: usize>(
    inputs: &[CycleInput<'_, M>],
    outs: Vec<CycleOut<'_>>,
    results: &mut [(Summary, CycleReport)],
    stop: &dyn Fn() -> bool,
) {
    use crate::method::rk::Method;
    use crate::method::tableau::{Dop853, Dopri5};
    let Some(first) = inputs.first() else { return };
    match first.cfg.opts.method {
        // One row (a lone `simulate()`) cannot fill lanes: one lane, without idle copies.
        Method::Dopri5 if inputs.len() == 1 => on_widest::<M, Dopri5, N, NF, 1>(inputs, outs, results, stop),
        Method::Dop853 if inputs.len() == 1 => on_widest::<M, Dop853, N, NF, 1>(inputs, outs, results, stop),
        Method::Dopri5 => on_widest::<M, Dopri5, N, NF, CYCLE_LANES>(inputs, outs, results, stop),
        Method::Dop853 => on_widest::<M, Dop853, N, NF, CYCLE_LANES>(inputs, outs, results, stop),
    }
}

fn on_widest<M: Host<N>, T: Tableau, const N: usize, const NF: usize, const L: usize>(
    inputs: &[CycleInput<'_, M>],
    outs: Vec<CycleOut<'_>>,
    results: &mut [(Summary, CycleReport)],
    stop: &dyn Fn() -> bool,
) {
    #[cfg(target_arch = "x86_64")]
    {
        #[target_feature(enable = "avx512f")]
        unsafe fn avx512<M: Host<N>, T: Tableau, const N: usize, const NF: usize, const L: usize>(
            inputs: &[CycleInput<'_, M>],
            outs: Vec<CycleOut<'_>>,
            results: &mut [(Summary, CycleReport)],
            stop: &dyn Fn() -> bool,
        ) {
            walk_rows::<M, T, N, NF, L>(inputs, outs, results, stop)
        }
        #[target_feature(enable = "avx2")]
        unsafe fn avx2<M: Host<N>, T: Tableau, const N: usize, const NF: usize, const L: usize>(
            inputs: &[CycleInput<'_, M>],
            outs: Vec<CycleOut<'_>>,
            results: &mut [(Summary, CycleReport)],
            stop: &dyn Fn() -> bool,
        ) {
            walk_rows::<M, T, N, NF, L>(inputs, outs, results, stop)
        }
        if std::arch::is_x86_feature_detected!("avx512f") {
            // SAFETY: the CPU supports AVX-512F, checked just above.
            return unsafe { avx512::<M, T, N, NF, L>(inputs, outs, results, stop) };
        }
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU supports AVX2, checked just above.
            return unsafe { avx2::<M, T, N, NF, L>(inputs, outs, results, stop) };
        }
    }
    walk_rows::<M, T, N, NF, L>(inputs, outs, results, stop)
}
