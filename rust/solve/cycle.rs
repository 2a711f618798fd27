//! One trajectory with the operating group cycling (MODEL.md "The operating group" and
//! its round two): the shots depend on the state. The state is the model's (q, q_dot)
//! followed by the carrier's (s, s_dot) and, with the port drive, the gas chamber's p_k.
//! The scalar integrator runs between breakpoints: each scheduled shot's pulse edges,
//! muzzle exit and drive edges (the port's opening and the bullet's exit as the tube's
//! end sees them), and under delayed control each of them and each event plus tau_c. On
//! every accepted step the carrier's events are located on the dense output
//! (`crate::solve::cycle_events`); the step is then thrown away and taken again to end
//! exactly at the event, where the action applies: a mode change, a side of a level, a
//! turn of the carrier, or the plastic return impact and the next shot's schedule.

use std::cell::RefCell;

use nalgebra::SVector;

use crate::error::CoreError;
use crate::method::rk::{Method, Options, Solver, Stats, Status, Step};
use crate::method::roots::root;
use crate::method::tableau::{self, Tableau};
use crate::models::burst::Burst;
use crate::models::carrier::{battery_reaction, mass_change_impact, return_impact, Carrier, FireMode, Firing, Host};
use crate::models::dynamics::Drive;
use crate::models::gas_port::PortDrive;
use crate::models::path_loads::{Direction, PathLoads};
use crate::models::shoulder_pad::ShoulderPad;
use crate::observe::cycle::{CycleReport, Outcome};
use crate::observe::summary::Summary;
use crate::solve::config::SolveConfig;
use crate::solve::cycle_events::{crossing, falls_below, turn_in, Event};
use crate::solve::cycle_forcing::Drives;
pub(crate) use crate::solve::cycle_forcing::Forcing;
use crate::solve::cycle_levels::Levels;
pub use crate::solve::cycle_record::CycleOut;
use crate::solve::cycle_record::{model_part, CarrierPeaks, Record};
use crate::solve::cycle_restarts::Restarts;
pub use crate::solve::cycle_rhs::Phase;
use crate::solve::cycle_rhs::{full_rhs_one, StageInputs};
use crate::solve::delay::Delayed;

/// The inputs of one cycling trajectory: the port drive if any (else the carrier's
/// impulse), and the loads along the path (all zero: none).
pub struct CycleInput<'a, M> {
    pub model: &'a M,
    pub carrier: &'a Carrier,
    pub port: Option<&'a PortDrive>,
    pub loads: &'a PathLoads,
    /// The shoulder as a one-sided pad with a grip (none: the model's linear shoulder).
    pub pad: Option<&'a ShoulderPad>,
    pub burst: &'a Burst,
    pub firing: &'a Firing,
    pub cfg: &'a SolveConfig,
}

/// Check a cycling solve's inputs: the model's rows are checked by its constructor.
#[allow(clippy::too_many_arguments)]
pub fn check_cycle(
    carrier: &Carrier,
    port: Option<&PortDrive>,
    loads: &PathLoads,
    burst: &Burst,
    firing: &Firing,
    ma: f64,
    theta0: f64,
    g: f64,
) -> Result<(), CoreError> {
    burst.validate()?;
    carrier.validate(ma, theta0, g)?;
    if let Some(p) = port {
        p.validate(burst.barrel_time, burst.muzzle_velocity, carrier.s_max)?;
    }
    loads.validate(carrier.s_max, carrier.s_feed, carrier.m_c)?;
    firing.validate(burst.rounds)
}

/// Trajectories solved by [`solve_cycle`], the scalar reference: production solves run on
/// lanes (`crate::solve::cycle_lanes`), so only tests and benches move it.
static SCALAR_CYCLE_SOLVES: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);

/// How many trajectories the scalar reference [`solve_cycle`] has solved in this process.
pub fn scalar_cycle_solves() -> u64 {
    SCALAR_CYCLE_SOLVES.load(std::sync::atomic::Ordering::Relaxed)
}

/// Solve one cycling trajectory on the scalar integrator (inputs validated:
/// [`check_cycle`]): the reference that the lane walk (`crate::solve::cycle_lanes`) equals
/// bit for bit. NF = N + 2, or N + 3 with the port drive (its chamber's pressure last).
pub fn solve_cycle<M: Host<N>, const N: usize, const NF: usize>(
    input: &CycleInput<'_, M>,
    out: CycleOut<'_>,
) -> (Summary, CycleReport) {
    SCALAR_CYCLE_SOLVES.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    assert_eq!(NF, N + 2 + usize::from(input.port.is_some()), "the full state is the model's, (s, s_dot) and p_k");
    match input.cfg.opts.method {
        Method::Dopri5 => Cycle::<M, N, NF>::new(input).run::<tableau::Dopri5>(out),
        Method::Dop853 => Cycle::<M, N, NF>::new(input).run::<tableau::Dop853>(out),
    }
}

pub(crate) struct Cycle<'a, M, const N: usize, const NF: usize> {
    pub(crate) input: &'a CycleInput<'a, M>,
    pub(crate) phase: Phase,
    /// The scheduled shots' starts (s).
    shots: Vec<f64>,
    /// Shots whose muzzle exit was recorded.
    exits: usize,
    /// Future breakpoints (s), sorted.
    pub(crate) agenda: Vec<f64>,
    pub(crate) t_stop: f64,
    unlocked: bool,
    short_stroke: bool,
    stuck: bool,
    travel: Vec<f64>,
    /// The carrier's peaks: this cycle's travel, its speed and the buffer's force.
    pub(crate) peaks: CarrierPeaks,
    pub(crate) delayed: RefCell<Delayed>,
    tau: Option<f64>,
    pub(crate) extra_fev: u64,
    /// The bolt face's reaction at the end of the last step checked (time s, N), valid
    /// within one segment.
    pub(crate) reaction_end: Option<(f64, f64)>,
    /// Whether loads act along the path (else no levels, no turns: round one's equations).
    pub(crate) loads_on: bool,
    /// Which way the carrier moves (sets the loads), while out of battery.
    pub(crate) dir: Direction,
    /// The levels of s watched, and on which side of each the carrier is.
    pub(crate) levels: Levels,
    /// The state holds p_k x this (m/Pa): [`PortDrive::state_scale`].
    pub(crate) pk_scale: f64,
    /// While vented: when it vented (s) and p_k then (Pa). The vented chamber decays in
    /// closed form, p_v exp(-(t - t_v) / tau_vent), and its state is held (the integrator
    /// would otherwise spend most of its steps following an exponential down to atol).
    pub(crate) vented_at: Option<(f64, f64)>,
    /// The vented chamber's decay is spent and no port is open: p_k = 0 until the next
    /// unlock, the vent not watched (`crate::solve::cycle_chamber`).
    pub(crate) chamber_empty: bool,
    /// Round two's features on (port drive or loads): steps and the first stage carried
    /// across segments (round one keeps its own choices, bit for bit).
    pub(crate) tuned: bool,
    /// The last accepted step's size (s) not cut to a segment's end, the next segment's
    /// first step when tuned.
    pub(crate) h_last: f64,
    /// When tuned, what began the current segment and the first steps its causes took.
    pub(crate) restarts: Restarts,
    /// With a one-sided pad: whether it presses (the shoulder's linear force >= 0).
    pub(crate) pressing: bool,
}

impl<'a, M: Host<N>, const N: usize, const NF: usize> Cycle<'a, M, N, NF> {
    pub(crate) fn new(input: &'a CycleInput<'a, M>) -> Self {
        Cycle {
            input,
            phase: Phase::Locked,
            shots: Vec::new(),
            exits: 0,
            agenda: Vec::new(),
            t_stop: input.cfg.t_end,
            unlocked: false,
            short_stroke: false,
            stuck: false,
            travel: Vec::new(),
            peaks: CarrierPeaks::default(),
            delayed: RefCell::new(Delayed::default()),
            tau: None,
            extra_fev: 0,
            reaction_end: None,
            loads_on: input.loads.any(),
            dir: Direction::Rearward,
            levels: Levels::new(input.loads, input.carrier.s_feed, input.port),
            pk_scale: input.port.map_or(1.0, |p| p.state_scale(input.carrier.m_c)),
            vented_at: None,
            chamber_empty: false,
            tuned: input.port.is_some() || input.loads.any() || input.loads.pickup() || input.pad.is_some(),
            h_last: 0.0,
            restarts: Restarts::new(),
            pressing: true,
        }
    }

    pub(crate) fn carrier(&self) -> &Carrier {
        self.input.carrier
    }

    /// The mass that moves with the carrier now: m_c, less the bolt while it is still
    /// locked with the barrel (s below s_u with the pick-up).
    pub(crate) fn moving(&self) -> Carrier {
        let (c, l) = (self.input.carrier, self.input.loads);
        if l.pickup() && !self.levels.is_above(l.s_u) {
            Carrier { m_c: c.m_c - l.m_bolt, ..*c }
        } else {
            *c
        }
    }

    /// The shoulder's linear force K1 (X0 - x) - C1 x_dot (N) at state `y`.
    pub(crate) fn shoulder_linear(&self, y: &SVector<f64, NF>) -> f64 {
        let (k1, c1, x0) = self.input.model.shoulder();
        ShoulderPad::linear(k1, c1, x0, y[0], y[M::DOF])
    }

    /// The pad's generalized force on x beyond the linear shoulder (N; 0 without a pad).
    fn pad_force(&self, y: &SVector<f64, NF>) -> f64 {
        match self.input.pad {
            None => 0.0,
            Some(pad) => {
                let (k1, c1, x0) = self.input.model.shoulder();
                pad.correction(k1, c1, x0, y[0], y[M::DOF], self.pressing)
            }
        }
    }

    /// Add breakpoint `t` (s), and under delayed control t + tau_c too.
    fn add_breakpoint(&mut self, t: f64) {
        for t in [Some(t), self.tau.map(|tau| t + tau)].into_iter().flatten() {
            let at = self.agenda.partition_point(|&b| b < t);
            if self.agenda.get(at) != Some(&t) {
                self.agenda.insert(at, t);
            }
        }
    }

    /// The drives of this trajectory's shots (`crate::solve::cycle_forcing`).
    fn drives(&self) -> Drives<'a> {
        Drives { burst: self.input.burst, carrier: self.input.carrier, port: self.input.port }
    }

    /// Schedule the next shot at `t` (s): its pulse edges, muzzle exit and drive edges.
    fn schedule(&mut self, t: f64) {
        let b = self.input.burst;
        self.shots.push(t);
        self.restarts.shot();
        for edge in self.drives().edges(t) {
            self.add_breakpoint(edge);
        }
        self.peaks.cycle_max = 0.0;
        self.unlocked = false;
        if self.shots.len() == b.rounds && self.input.firing.early_end {
            // The outcome is decided: the solve ends past the last pulse plus the fixed
            // mode's tail (one nominal period).
            self.t_stop = self.t_stop.min(t + self.drives().shot_extent() + b.period());
        }
    }

    /// The forcing on the segment starting at `a` (s).
    pub(crate) fn forcing(&self, a: f64) -> Forcing {
        self.drives().forcing(&self.shots, a)
    }

    /// The force on the carrier from the gas (N) at `t` (s), state `y`: the half-sines
    /// acting, or the chamber's A_k p_k.
    fn carrier_force(&self, forcing: &Forcing, t: f64, y: &SVector<f64, NF>) -> f64 {
        match self.input.port {
            Some(p) => p.a_k * self.chamber_pressure(p, t, y),
            None => self.drives().impulse_force(forcing, t),
        }
    }

    /// The loads along the path (N, >= 0) against motion in `dir` where the carrier is.
    pub(crate) fn path_load(&self, dir: Direction) -> f64 {
        self.input.loads.load(dir, self.carrier().s_feed, |l| self.levels.is_above(l))
    }

    /// What a stage's right-hand side takes of this trajectory in `phase` under `forcing`,
    /// the loads against `dir`, at `t` (s) and state `y` (`crate::solve::cycle_rhs`).
    pub(crate) fn stage_inputs(
        &self,
        phase: Phase,
        dir: Direction,
        forcing: &Forcing,
        t: f64,
        y: &SVector<f64, NF>,
    ) -> StageInputs {
        let (s, sd) = match phase {
            Phase::Locked => (0.0, 0.0),
            Phase::Stuck => (y[N], 0.0),
            Phase::Free | Phase::Contact => (y[N], y[N + 1]),
        };
        let (f_c, f_b) = match phase {
            Phase::Free | Phase::Contact => {
                let f_b = if phase == Phase::Contact { self.carrier().buffer_bracket(s, sd) } else { 0.0 };
                // The loads oppose the motion: along -sign(dir) on s, as the buffer's force does.
                let f_b = if self.loads_on { f_b + dir.sign() * self.path_load(dir) } else { f_b };
                (self.carrier_force(forcing, t, y), f_b)
            }
            Phase::Locked | Phase::Stuck => (0.0, 0.0),
        };
        let chamber = match (self.input.port, self.vented_at) {
            (Some(p), None) => {
                let p_k = y[N + 2] / self.pk_scale;
                self.pk_scale * p.chamber_rate(p_k, s, sd, Drives::tube_pressure(p, forcing, t))
            }
            _ => 0.0,
        };
        StageInputs {
            phase,
            carrier: self.moving().coeffs(),
            weapon: self.input.model.weapon(),
            s,
            sd,
            f_c,
            f_b,
            extra: self.pad_force(y),
            chamber,
        }
    }

    /// dy/dt of the full state in `phase` under `forcing`, the loads against `dir`.
    pub(crate) fn deriv_dir(
        &self,
        phase: Phase,
        dir: Direction,
        forcing: &Forcing,
        t: f64,
        y: &SVector<f64, NF>,
    ) -> SVector<f64, NF> {
        let drive = Drive { gas: forcing.gas.gas(t), aim: self.delayed.borrow().aim(t) };
        full_rhs_one::<M, N, NF>(self.input.model, drive, y, &self.stage_inputs(phase, dir, forcing, t, y))
    }

    /// dy/dt of the full state in `phase` under `forcing`.
    pub(crate) fn deriv(&self, phase: Phase, forcing: &Forcing, t: f64, y: &SVector<f64, NF>) -> SVector<f64, NF> {
        self.deriv_dir(phase, self.dir, forcing, t, y)
    }

    /// How much the bolt face must push (N) at state `y` in battery to hold the carrier,
    /// less what the loads can hold at battery against a rearward start (static friction
    /// and a hammer whose window starts there): it unlocks where this falls below 0.
    pub(crate) fn reaction(&self, forcing: &Forcing, t: f64, y: &SVector<f64, NF>) -> f64 {
        let yb: SVector<f64, N> = model_part(y);
        let drive = Drive { gas: forcing.gas.gas(t), aim: self.delayed.borrow().aim(t) };
        let n = battery_reaction(
            self.input.model,
            &self.moving(),
            drive,
            &yb,
            self.carrier_force(forcing, t, y),
            self.pad_force(y),
        );
        if self.loads_on {
            n + self.input.loads.load(Direction::Rearward, self.carrier().s_feed, |l| l <= 0.0)
        } else {
            n
        }
    }

    /// Leave battery: rearward, below every level.
    fn unlock(&mut self) {
        self.phase = Phase::Free;
        self.unlocked = true;
        self.dir = Direction::Rearward;
        self.levels.reset();
        self.chamber_empty = false;
    }

    /// The burst is over at `t` (s): no more shots; a default end comes one nominal period
    /// past the later of `t` and the last shot's pulse.
    fn burst_over(&mut self, t: f64) {
        if self.input.firing.early_end {
            let last = self.shots.last().copied().unwrap_or(0.0);
            self.t_stop = self.t_stop.min(t.max(last + self.drives().shot_extent()) + self.input.burst.period());
        }
    }

    /// The earliest event inside an accepted step, if any: (time, event)
    /// (`crate::solve::cycle_events` says which).
    pub(crate) fn locate(&mut self, forcing: &Forcing, step: &Step<'_, NF>) -> Option<(f64, Event)> {
        let c = *self.carrier();
        let mut found: Option<(f64, Event)> = None;
        let mut keep = |t: Option<f64>, e: Event| {
            if let Some(t) = t {
                if found.is_none_or(|(tf, _)| t < tf) {
                    found = Some((t, e));
                }
            }
        };
        match self.phase {
            Phase::Locked => keep(self.unlock_in(forcing, step), Event::Unlock),
            Phase::Stuck => {}
            Phase::Free => {
                keep(crossing(step, N, c.s_max, true), Event::Contact);
                keep(crossing(step, N, 0.0, false), Event::Return);
            }
            Phase::Contact => {
                let bracket = |y: &SVector<f64, NF>| c.buffer_bracket(y[N], y[N + 1]);
                let (b0, b1) = (bracket(step.y_old), bracket(step.y_new));
                if b0 > 0.0 && b1 <= 0.0 {
                    keep(Some(root(step.t_old, step.t_new, b0, b1, |t| bracket(&step.eval(t)))), Event::Separate);
                }
            }
        }
        if self.input.pad.is_some_and(|p| p.one_sided) {
            keep(self.pad_in(step), Event::Pad);
        }
        if matches!(self.phase, Phase::Free | Phase::Contact) {
            let watched = |&i: &usize| self.levels.watched(i, self.dir, self.chamber_empty);
            for i in (0..self.levels.n).filter(watched) {
                keep(crossing(step, N, self.levels.at[i], !self.levels.above[i]), Event::Level(i));
            }
            if self.loads_on {
                keep(turn_in(step, N + 1, self.dir), Event::Turn);
            }
        }
        found
    }

    /// Where a one-sided pad's linear force changes sign against `pressing` inside the step
    /// (checked at its ends and its middle).
    fn pad_in(&self, step: &Step<'_, NF>) -> Option<f64> {
        let g = |y: &SVector<f64, NF>| if self.pressing { self.shoulder_linear(y) } else { -self.shoulder_linear(y) };
        let (t0, t1, tm) = (step.t_old, step.t_new, 0.5 * (step.t_old + step.t_new));
        let ends = (g(step.y_old), g(&step.eval(tm)), g(step.y_new));
        falls_below((t0, tm, t1), ends, |t| g(&step.eval(t)))
    }

    /// Where the bolt face's reaction falls below 0 inside a step in battery.
    fn unlock_in(&mut self, forcing: &Forcing, step: &Step<'_, NF>) -> Option<f64> {
        let (t0, t1) = (step.t_old, step.t_new);
        // The reaction at the step's start is the one at the previous step's end (the same
        // state and forcing), except at a segment's first step.
        let n0 = match self.reaction_end {
            Some((t, n)) if t == t0 => n,
            _ => {
                self.extra_fev += 1;
                self.reaction(forcing, t0, step.y_old)
            }
        };
        // The end and the middle: a reaction that dips below 0 inside one step.
        let tm = 0.5 * (t0 + t1);
        let (nm, n1) = (self.reaction(forcing, tm, &step.eval(tm)), self.reaction(forcing, t1, step.y_new));
        self.extra_fev += 2;
        self.reaction_end = Some((t1, n1));
        let mut evals = 0;
        let t = falls_below((t0, tm, t1), (n0, nm, n1), |t| {
            evals += 1;
            self.reaction(forcing, t, &step.eval(t))
        });
        self.extra_fev += evals;
        t
    }

    /// Apply `event` at time `t` (s) to the state `y` reached there.
    pub(crate) fn apply(&mut self, event: Event, t: f64, y: &mut SVector<f64, NF>, rec: &mut Record<'_, M, N, NF>) {
        let c = *self.carrier();
        match event {
            Event::Unlock => self.unlock(),
            Event::Contact => self.phase = Phase::Contact,
            Event::Separate => self.phase = Phase::Free,
            Event::Level(i) => {
                let before = self.moving();
                self.levels.above[i] = !self.levels.above[i];
                if self.levels.vent == Some(i) {
                    self.vent_flip(t, y, rec);
                }
                self.bolt_changes(&before, y);
            }
            Event::Pad => self.pressing = !self.pressing,
            Event::Turn => self.turn(t, y),
            Event::Return => {
                let mut yb: SVector<f64, N> = model_part(y);
                return_impact(self.input.model, &self.moving(), &mut yb, y[N + 1]);
                for i in 0..N {
                    y[i] = yb[i];
                }
                y[N] = 0.0;
                y[N + 1] = 0.0;
                self.phase = Phase::Locked;
                self.travel.push(self.peaks.cycle_max);
                let b = self.input.burst;
                if self.peaks.cycle_max < c.s_feed {
                    self.short_stroke = true;
                    self.burst_over(t);
                } else if self.shots.len() < b.rounds {
                    let k = self.shots.len();
                    let next = match self.input.firing.mode {
                        FireMode::Semi => self.input.firing.pulls[k].max(t + c.t_lock),
                        _ => t + c.t_lock,
                    };
                    self.schedule(next);
                }
            }
        }
        if event != Event::Pad && self.input.pad.is_some() {
            // An impact can move the shoulder's force across 0 (the return's jump in x_dot):
            // the pad's state from the state reached.
            self.pressing = self.shoulder_linear(y) >= 0.0;
        }
        self.restarts.event(event);
        self.add_breakpoint(t);
    }

    /// After a level's side changed: if the moving mass changed from `before` (the bolt
    /// picked up at s_u, or stopped there, chambered), the plastic impact: on the pick-up
    /// (m_c - m_bolt) s_dot- = m_c s_dot+, at the stop s_dot kept; the other coordinates'
    /// momenta kept.
    fn bolt_changes(&mut self, before: &Carrier, y: &mut SVector<f64, NF>) {
        let after = self.moving();
        if after.m_c == before.m_c {
            return;
        }
        let (s, sd) = (y[N], y[N + 1]);
        let sd_after = if after.m_c > before.m_c { before.m_c * sd / after.m_c } else { sd };
        let mut yb: SVector<f64, N> = model_part(y);
        mass_change_impact(self.input.model, before, &after, &mut yb, s, sd, sd_after);
        for i in 0..N {
            y[i] = yb[i];
        }
        y[N + 1] = sd_after;
    }

    /// The carrier stops (s_dot = 0 at `t`, away from the stops) with loads along the path:
    /// it moves on the way its acceleration under that way's loads points (the loads
    /// reversed, or, if it only touched 0, kept), else static friction holds it: stuck,
    /// a malfunction that ends the burst.
    fn turn(&mut self, t: f64, y: &mut SVector<f64, NF>) {
        let forcing = self.forcing(t);
        let moves = |me: &Self, dir: Direction| me.deriv_dir(me.phase, dir, &forcing, t, y)[N + 1] * dir.sign() > 0.0;
        let new = self.dir.flipped();
        if moves(self, new) {
            self.dir = new;
            self.levels.reread(y[N]);
        } else if !moves(self, self.dir) {
            y[N + 1] = 0.0;
            self.phase = Phase::Stuck;
            self.stuck = true;
            self.burst_over(t);
        }
        self.extra_fev += 2;
    }

    fn run<T: Tableau>(mut self, out: CycleOut<'a>) -> (Summary, CycleReport) {
        let (opts, mut y, mut rec) = self.begin::<T>(out);
        let mut solver = Solver::<T>::new(opts);
        let mut t = 0.0;
        while t < self.t_stop {
            let forcing = self.forcing(t);
            self.restart(&mut rec, t, &mut y, &forcing);
            match self.segment(&mut solver, &mut rec, &mut y, t, &forcing) {
                Ok(reached) => t = reached,
                Err((status, at)) => return self.failed(solver.stats(), status, at),
            }
        }
        self.finish(solver.stats(), &mut rec, t, &y)
    }

    /// The solve's start: the delayed control's history, the integrator's options (the step
    /// capped at the delay under active control), the state at 0, the recorder writing to
    /// `out`, and the first shot scheduled at 0.
    pub(crate) fn begin<T: Tableau>(&mut self, out: CycleOut<'a>) -> (Options, SVector<f64, NF>, Record<'a, M, N, NF>) {
        let model = self.input.model;
        self.delayed.get_mut().start(model, T::DENSE_COEFFS);
        if self.delayed.get_mut().is_active() {
            self.tau = Some(model.control().tau_c);
        }
        let opts = self.delayed.borrow().options(&self.input.cfg.opts);
        let y0 = model.initial_state();
        let y = SVector::<f64, NF>::from_fn(|i, _| if i < N { y0[i] } else { 0.0 });
        let rec = Record::<M, N, NF>::new(model, out, &y);
        self.schedule(0.0);
        (opts, y, rec)
    }

    /// Whether the solve has reached its end at `t` (s).
    pub(crate) fn over(&self, t: f64) -> bool {
        t >= self.t_stop
    }

    /// The shooter's aim torques at `t` (s) (-0.0 when passive).
    pub(crate) fn aim(&self, t: f64) -> crate::models::control::Aim {
        self.delayed.borrow().aim(t)
    }

    /// The solve's results at its end `t` (s), state `y`, with the integrator's counters
    /// `counted`.
    pub(crate) fn finish(
        &mut self,
        counted: Stats,
        rec: &mut Record<'_, M, N, NF>,
        t: f64,
        y: &SVector<f64, NF>,
    ) -> (Summary, CycleReport) {
        // A muzzle exit at the end itself (a breakpoint, so the state is exact there).
        self.record_exits(rec, t, y);
        let stats = self.stats(counted);
        let summary = rec.tracker.summary(self.input.model, &model_part::<N, NF>(y), stats, t);
        (summary, self.report(t, y))
    }

    /// The results of a solve that failed with `status` at `at` (s), with the integrator's
    /// counters `counted`.
    pub(crate) fn failed(&self, counted: Stats, status: Status, at: f64) -> (Summary, CycleReport) {
        (Summary::failed(status, at, self.stats(counted)), CycleReport::failed())
    }

    /// At a restart at time `t` (s) under the segment's `forcing`: the muzzle exits reached
    /// (each is a breakpoint, so the state is exact there), an unlock where the face would
    /// have to pull (else its reaction, the first step's start), and the breakpoints passed.
    pub(crate) fn restart(
        &mut self,
        rec: &mut Record<'_, M, N, NF>,
        t: f64,
        y: &mut SVector<f64, NF>,
        forcing: &Forcing,
    ) {
        self.restarts.segment();
        self.record_exits(rec, t, y);
        self.empty_spent_chamber(forcing, t, y, rec);
        self.reaction_end = None;
        if self.phase == Phase::Locked {
            let n = self.reaction(forcing, t, y);
            self.extra_fev += 1;
            if n < 0.0 {
                self.unlock();
            } else {
                self.reaction_end = Some((t, n));
            }
        }
        while self.agenda.first().is_some_and(|&b| b <= t * (1.0 + 1e3 * f64::EPSILON)) {
            self.agenda.remove(0);
        }
    }

    /// The shots' values at the muzzle exits reached by time `t` (s), the state `y` there.
    fn record_exits(&mut self, rec: &mut Record<'_, M, N, NF>, t: f64, y: &SVector<f64, NF>) {
        let burst = self.input.burst;
        while self.exits < self.shots.len() && self.shots[self.exits] + burst.barrel_time <= t {
            rec.shot(self.input.model, self.exits, &model_part::<N, NF>(y), burst.muzzle_velocity);
            self.exits += 1;
        }
    }

    /// The solve's counters: the integrator's `counted`, with the evaluations outside it and
    /// the delayed control's history.
    pub(crate) fn stats(&self, counted: Stats) -> Stats {
        Stats { nhistory: self.delayed.borrow().peak(), nfev: counted.nfev + self.extra_fev, ..counted }
    }

    /// What the operating group did, at the end `t` (s) with the state `y`. A round counts
    /// as fired once its bullet has left the muzzle within the solve: a shot scheduled past
    /// the end (or whose muzzle exit is) is not one.
    fn report(&self, t: f64, y: &SVector<f64, NF>) -> CycleReport {
        let fired = &self.shots[..self.exits];
        // (A shot scheduled but not fired yet follows a cycle that returned: it unlocked.)
        let never_unlocked = !self.unlocked
            && self.phase == Phase::Locked
            && fired.len() == self.shots.len()
            && fired.last().is_some_and(|&s| s + self.drives().drive_end() <= t);
        let outcome = if self.stuck {
            Outcome::Stuck
        } else if self.short_stroke || (fired.len() < self.input.burst.rounds && never_unlocked) {
            Outcome::ShortStroke
        } else if fired.len() == self.input.burst.rounds {
            Outcome::Complete
        } else {
            Outcome::CutByTEnd
        };
        CycleReport {
            shot_times: fired.to_vec(),
            travel: self.travel.clone(),
            outcome,
            carrier_peak_velocity: self.peaks.speed,
            peak_buffer_force: self.peaks.buffer_force,
            s_end: y[N],
            sd_end: y[N + 1],
        }
    }
}
