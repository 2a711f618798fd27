//! Cycling trajectories L at a time (`crate::solve::cycle`). Each lane runs its own
//! trajectory's logic as the scalar path does, with the same pieces: its segments' two
//! passes and events (`crate::solve::cycle_pass`), the integrator's start, attempts and
//! judgement (`Solver::start_segment`, `next_attempt`, `judge_attempt`) and the recorder.
//! Only the stages' right-hand sides run side by side, on lanes
//! ([`crate::solve::cycle_rhs::full_rhs_lanes`]), which is most of a cycling step's work.
//! Each lane's bits are those of its trajectory alone on the scalar path, so a row's results
//! do not depend on its neighbours, on L or on the CPU.

use std::cell::RefCell;

use nalgebra::SVector;

use crate::method::combine::stage_input;
use crate::method::rk::{Fsal, Solver, Step};
use crate::method::simd::F;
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

/// Lanes per group: four fill an AVX2 register, and on AVX-512 four beat eight (the
/// carrier's system in eight lanes spills registers; docs/performance.md).
pub const CYCLE_LANES: usize = 4;

/// One lane's trajectory and where its integration stands.
struct Walk<'a, M: Host<N>, T: Tableau, const N: usize, const NF: usize> {
    /// Index of its row (into the outputs).
    row: usize,
    cycle: Cycle<'a, M, N, NF>,
    solver: Solver<T>,
    rec: Record<'a, M, N, NF>,
    y: SVector<f64, NF>,
    k: T::Stages<SVector<f64, NF>>,
    /// The current segment's start (s) and forcing, its pass and that pass's FSAL carry;
    /// `in_pass` while the integrator is inside a pass.
    t: f64,
    forcing: Forcing,
    pass: Pass<NF>,
    carry: Option<Fsal<NF>>,
    in_pass: bool,
}

/// What a lane has to do next.
enum Next {
    /// Attempt a step from t of size h (s, s).
    Attempt(f64, f64),
    /// The trajectory is over: its results.
    Done(Box<(Summary, CycleReport)>),
}

impl<'a, M: Host<N>, T: Tableau, const N: usize, const NF: usize> Walk<'a, M, T, N, NF> {
    fn new(row: usize, input: &'a CycleInput<'a, M>, out: CycleOut<'a>) -> Self {
        let mut cycle = Cycle::new(input);
        let (solver, y, rec) = cycle.begin::<T>(out);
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
        let k = T::stages(SVector::zeros());
        Walk { row, cycle, solver, rec, y, k, t: 0.0, forcing, pass, carry: None, in_pass: false }
    }

    /// On to the next attempt, through the segments' starts and the passes' ends that come
    /// first (what `Cycle::run` and `Cycle::segment` do between the integrator's steps).
    fn next(&mut self) -> Next {
        loop {
            if self.in_pass {
                match self.solver.next_attempt() {
                    Ok((t, h)) => return Next::Attempt(t, h),
                    Err((status, at)) => return Next::Done(Box::new(self.cycle.failed(&self.solver, status, at))),
                }
            }
            if self.cycle.over(self.t) {
                let done = self.cycle.finish(&self.solver, &mut self.rec, self.t, &self.y);
                return Next::Done(Box::new(done));
            }
            self.forcing = self.cycle.forcing(self.t);
            self.cycle.restart(&mut self.rec, self.t, &mut self.y, &self.forcing);
            self.pass = self.cycle.first_pass(&self.forcing, self.t, &self.y);
            self.start_pass();
        }
    }

    /// Start the integrator on the current pass; an empty one ends at once.
    fn start_pass(&mut self) {
        loop {
            self.carry = self.cycle.carry(&self.pass);
            let (cycle, forcing, phase) = (&self.cycle, &self.forcing, self.pass.phase);
            let mut f = |tt: f64, yy: &SVector<f64, NF>| cycle.deriv(phase, forcing, tt, yy);
            let Pass { start, end, h0, .. } = self.pass;
            if self.solver.start_segment(&mut f, start, end, &self.y, self.k.as_mut(), &mut self.carry, h0) {
                self.in_pass = true;
                return;
            }
            // An empty pass: it ends where it starts.
            if !self.pass_over(start) {
                return;
            }
        }
    }

    /// The pass ended at `reached` (s): true if a retake follows (to be started), else the
    /// segment is over and the next begins at the next `next`.
    fn pass_over(&mut self, reached: f64) -> bool {
        self.in_pass = false;
        match self.cycle.pass_over(&mut self.pass, reached, &mut self.y, &mut self.rec) {
            None => true,
            Some(t) => {
                self.t = t;
                false
            }
        }
    }

    /// The stage inputs and drive at stage time `ts` (s), stage state `ys`.
    fn stage(&self, ts: f64, ys: &SVector<f64, NF>) -> (StageInputs, Gas, Aim) {
        let c = &self.cycle;
        let inputs = c.stage_inputs(self.pass.phase, c.dir, &self.forcing, ts, ys);
        (inputs, self.forcing.gas.gas(ts), c.aim(ts))
    }

    /// The attempt (t, h) judged once its stages are in; the trajectory's results if it ended.
    fn judge(&mut self, at: (f64, f64)) -> Option<Box<(Summary, CycleReport)>> {
        let Walk { cycle, solver, rec, y, k, forcing, pass, carry, .. } = self;
        let phase = pass.phase;
        let this = RefCell::new(cycle);
        let mut f = |tt: f64, yy: &SVector<f64, NF>| this.borrow().deriv(phase, forcing, tt, yy);
        let mut observe = |step: &Step<'_, NF>| this.borrow_mut().on_step(pass, forcing, step, rec);
        let end = solver.judge_attempt(&mut f, at, y, k.as_mut(), carry, Some(&mut observe));
        match end {
            None => None,
            Some((crate::method::rk::Status::Success, reached)) => {
                if self.pass_over(reached) {
                    self.start_pass();
                }
                None
            }
            Some((status, at)) => Some(Box::new(self.cycle.failed(&self.solver, status, at))),
        }
    }
}

/// Solve the cycling trajectories of `inputs` (validated), their outputs in `outs`, L at a
/// time; `results[i]` gets row i's summary and report. `stop()` is asked between rows.
#[inline(always)]
pub fn walk_rows<M: Host<N>, T: Tableau, const N: usize, const NF: usize, const L: usize>(
    inputs: &[CycleInput<'_, M>],
    outs: Vec<CycleOut<'_>>,
    results: &mut [(Summary, CycleReport)],
    stop: &dyn Fn() -> bool,
) {
    let mut outs = outs.into_iter();
    let mut next_row = 0;
    let mut lanes: [Option<Walk<'_, M, T, N, NF>>; L] = std::array::from_fn(|_| None);
    let mut coef = M::zero_lanes::<L>();
    let mut at = [(0.0, 0.0); L];
    loop {
        // Every lane on its next attempt: refilled from the next row when its row is over.
        for l in 0..L {
            loop {
                if lanes[l].is_none() {
                    if next_row == inputs.len() || stop() {
                        break;
                    }
                    let out = outs.next().expect("an output per row");
                    inputs[next_row].model.set_lane(&mut coef, l);
                    lanes[l] = Some(Walk::new(next_row, &inputs[next_row], out));
                    next_row += 1;
                }
                let walk = lanes[l].as_mut().expect("a lane just filled");
                match walk.next() {
                    Next::Attempt(t, h) => {
                        at[l] = (t, h);
                        break;
                    }
                    Next::Done(r) => {
                        results[walk.row] = *r;
                        lanes[l] = None;
                    }
                }
            }
        }
        let Some(first) = lanes.iter().position(Option::is_some) else { return };
        stages::<M, T, N, NF, L>(&mut lanes, first, &coef, &at);
        for l in 0..L {
            if let Some(walk) = lanes[l].as_mut() {
                if let Some(r) = walk.judge(at[l]) {
                    results[walk.row] = *r;
                    lanes[l] = None;
                }
            }
        }
    }
}

/// The stages 1..S of every lane's attempt `at`, their right-hand sides on lanes (idle
/// lanes copy lane `first`'s inputs; their results are not used).
#[inline(always)]
fn stages<M: Host<N>, T: Tableau, const N: usize, const NF: usize, const L: usize>(
    lanes: &mut [Option<Walk<'_, M, T, N, NF>>; L],
    first: usize,
    coef: &M::Lanes<L>,
    at: &[(f64, f64); L],
) {
    for s in 1..T::S {
        let mut y = [[0.0; L]; NF];
        let mut axial = [0.0; L];
        let (mut normal_v, mut normal_h, mut pitch, mut yaw) = ([0.0; L], [0.0; L], [-0.0; L], [-0.0; L]);
        let mut inputs: [Option<StageInputs>; L] = [None; L];
        for l in 0..L {
            let Some(walk) = lanes[l].as_ref() else { continue };
            let (t, h) = at[l];
            let ys = stage_input::<T, _>(&walk.y, walk.k.as_ref(), s, &h);
            let (inp, gas, aim) = walk.stage(T::stage_time(s, t, h), &ys);
            for i in 0..NF {
                y[i][l] = ys[i];
            }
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
        let models: [&M; L] = std::array::from_fn(|l| {
            let src = if lanes[l].is_some() { l } else { first };
            lanes[src].as_ref().expect("an active lane").cycle.input.model
        });
        let gas = Gas { axial: F(axial), normal_v: F(normal_v), normal_h: F(normal_h) };
        let drive = Drive { gas, aim: Aim { pitch: F(pitch), yaw: F(yaw) } };
        let k = full_rhs_lanes::<M, N, NF, L>(&models, coef, drive, &y, &inputs);
        for (l, lane) in lanes.iter_mut().enumerate() {
            if let Some(walk) = lane.as_mut() {
                walk.k.as_mut()[s] = SVector::from_fn(|i, _| k[i][l]);
            }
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
