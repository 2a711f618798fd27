//! Adaptive embedded Runge-Kutta integration after Hairer, Norsett & Wanner's DOPRI5
//! and DOP853: the error norm with atol + rtol max(|y0|, |y1|), their step-size
//! controllers, automatic initial step, FSAL and dense output. The pair is a type
//! parameter ([`crate::method::tableau::Tableau`]); [`Dopri5`] and [`Dop853`] name the two.
//!
//! The integrator works one smooth segment at a time: it lands exactly on the
//! segment end, and the caller restarts it on the next segment (re-evaluating the
//! right-hand side there, since the force may jump at a pulse edge).

use std::marker::PhantomData;
use std::ops::ControlFlow;

use nalgebra::SVector;

use crate::error::CoreError;
use crate::method::combine::{solution, stage_input};
use crate::method::fastmath::{exp_ctrl, ln_ctrl};
use crate::method::stepcontrol::{Factors, LaneControl};
pub use crate::method::stepcontrol::{Stats, Status};
use crate::method::tableau::{Dense, Tableau};

/// Which embedded pair a solve runs (the run-time choice; [`Tableau`] is the type).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Method {
    /// Dormand-Prince 5(4), Hairer's DOPRI5.
    #[default]
    Dopri5,
    /// Dormand-Prince 8(5,3), Hairer's DOP853: fewer steps at tight tolerances.
    Dop853,
}

impl Method {
    /// Every pair and its name, the one list (the Python layer reads it from here).
    pub const ALL: [(Method, &'static str); 2] = [(Method::Dopri5, "dopri5"), (Method::Dop853, "dop853")];

    pub fn from_name(name: &str) -> Result<Method, CoreError> {
        crate::error::choose("method", name, &Self::ALL)
    }

    pub fn name(self) -> &'static str {
        Self::ALL.iter().find(|(m, _)| *m == self).map(|(_, n)| *n).expect("every pair is in ALL")
    }
}

/// Tolerances and limits.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Options {
    pub rtol: f64,
    pub atol: f64,
    /// Maximum number of attempted steps over the whole solve (all segments).
    pub max_steps: u64,
    /// Largest step allowed (s).
    pub h_max: f64,
    pub method: Method,
}

impl Default for Options {
    fn default() -> Self {
        Options { rtol: 1e-6, atol: 1e-9, max_steps: 100_000, h_max: f64::INFINITY, method: Method::Dopri5 }
    }
}

/// One accepted step, handed to the observer: its ends and its dense output.
pub struct Step<'a, const N: usize> {
    pub t_old: f64,
    pub t_new: f64,
    pub y_old: &'a SVector<f64, N>,
    pub y_new: &'a SVector<f64, N>,
    dense: Dense<N>,
}

impl<'a, const N: usize> Step<'a, N> {
    /// The step from its ends and its slots `k` (f at the stages); `f` evaluates the
    /// right-hand side for pairs whose dense output needs extra stages (DOP853).
    pub fn new<T: Tableau>(
        t_old: f64,
        t_new: f64,
        y_old: &'a SVector<f64, N>,
        y_new: &'a SVector<f64, N>,
        k: &[SVector<f64, N>],
        f: impl FnMut(f64, &SVector<f64, N>) -> SVector<f64, N>,
    ) -> Self {
        let dense = T::dense(t_old, t_new - t_old, y_old, y_new, k, f);
        Step { t_old, t_new, y_old, y_new, dense }
    }

    /// The step's dense output (what a delay equation's history keeps).
    pub fn dense(&self) -> &Dense<N> {
        &self.dense
    }

    /// The pair's continuous extension at time t in [t_old, t_new] (DOPRI5: 4th order,
    /// DOP853: 7th order).
    #[inline]
    pub fn eval(&self, t: f64) -> SVector<f64, N> {
        let s = (t - self.t_old) / (self.t_new - self.t_old);
        self.dense.eval(self.y_old, s)
    }

    /// The extremum of component `i` inside the step, where component `di` (its
    /// derivative) changes sign: the root of the dense output's component `di` by Newton's
    /// method on the step fraction, kept inside the shrinking sign bracket (bisection
    /// where a Newton step would leave it); 4-6 evaluations where regula falsi took ~20.
    pub fn extremum(&self, i: usize, di: usize) -> f64 {
        let (f0, f1) = (self.y_old[di], self.y_new[di]);
        let (mut lo, mut hi) = (0.0, 1.0);
        let mut s = f0 / (f0 - f1);
        if !(s > 0.0 && s < 1.0) {
            s = 0.5;
        }
        for _ in 0..60 {
            let (f, df) = self.dense.eval_component_slope(self.y_old, s, di);
            if f == 0.0 {
                break;
            }
            if (f > 0.0) == (f0 > 0.0) {
                lo = s;
            } else {
                hi = s;
            }
            let newton = s - f / df;
            let next = if newton > lo && newton < hi { newton } else { 0.5 * (lo + hi) };
            let converged = (next - s).abs() <= 4.0 * f64::EPSILON || hi - lo <= 4.0 * f64::EPSILON;
            s = next;
            if converged {
                break;
            }
        }
        self.dense.eval_component_slope(self.y_old, s, i).0
    }
}

/// One component's share of the error ratio: the pair's error parts from its stage
/// values `k(j)`, scaled by atol + rtol max(|y|, |y_new|) and squared. The scalar
/// [`error_ratio`] and the lane engine both sum these, so their arithmetic is one.
#[inline(always)]
pub fn error_terms<T: Tableau>(k: impl Fn(usize) -> f64, y: f64, y_new: f64, h: f64, opts: &Options) -> [f64; 2] {
    let sk = opts.atol + opts.rtol * y.abs().max(y_new.abs());
    let e = T::component_error(k, h);
    let (r0, r1) = (e[0] / sk, e[1] / sk);
    [r0 * r0, r1 * r1]
}

/// The error ratio of one step (the norm the controller sees): the [`error_terms`] of
/// every component summed, then combined by the pair. `k(j, c)` is slot j, component c.
#[inline(always)]
pub fn error_ratio<T: Tableau, const N: usize>(
    k: impl Fn(usize, usize) -> f64,
    y: &SVector<f64, N>,
    y_new: &SVector<f64, N>,
    h: f64,
    opts: &Options,
) -> f64 {
    let mut sums = [0.0; 2];
    for c in 0..N {
        let [e0, e1] = error_terms::<T>(|j| k(j, c), y[c], y_new[c], h, opts);
        sums[0] += e0;
        sums[1] += e1;
    }
    T::error_ratio(sums, h, N)
}

/// [`error_ratio`] of L lanes at once: slot j of component c of lane l at `k[j][c][l]`, the
/// states `y` and `y_new` and the steps `h` (s) as columns; the same arithmetic per lane.
#[inline(always)]
pub fn error_ratios<T: Tableau, const L: usize, const N: usize>(
    k: &[[[f64; L]; N]],
    y: &[[f64; L]; N],
    y_new: &[[f64; L]; N],
    h: &[f64; L],
    opts: &Options,
) -> [f64; L] {
    let mut sums = [[0.0; L]; 2];
    for c in 0..N {
        for l in 0..L {
            let [e0, e1] = error_terms::<T>(|j| k[j][c][l], y[c][l], y_new[c][l], h[l], opts);
            sums[0][l] += e0;
            sums[1][l] += e1;
        }
    }
    std::array::from_fn(|l| T::error_ratio([sums[0][l], sums[1][l]], h[l], N))
}

/// Lane `l` of `ctl` starts the segment [t0, t1] (t1 > t0) from state `y`: f there
/// `carried` (the caller vouches for it) or evaluated, then the first step `h0` clamped to
/// the segment and `opts.h_max`, or else [`initial_step`]; the evaluations counted. Returns
/// f(t0, y). The scalar integrator's segment start and the cycling lane walk's, one rule.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub fn start_lane<T: Tableau, const N: usize, const L: usize, F>(
    ctl: &mut LaneControl<L>,
    l: usize,
    opts: &Options,
    f: &mut F,
    (t0, t1): (f64, f64),
    y: &SVector<f64, N>,
    carried: Option<SVector<f64, N>>,
    h0: Option<f64>,
) -> SVector<f64, N>
where
    F: FnMut(f64, &SVector<f64, N>) -> SVector<f64, N>,
{
    let span = t1 - t0;
    let f0 = match carried {
        Some(f0) => f0,
        None => {
            ctl.add_lane_evaluations(l, 1);
            f(t0, y)
        }
    };
    let h = match h0 {
        Some(h) if h > 0.0 => h.min(span).min(opts.h_max),
        _ => {
            ctl.add_lane_evaluations(l, 1);
            initial_step::<T, N, F>(opts, f, t0, y, &f0, span)
        }
    };
    ctl.begin_segment(l, t0, t1, h);
    f0
}

/// Hairer's `hinit`: a first step from the size of f and a finite-difference
/// estimate of the second derivative. Calls `f` once; returns the step (s).
pub fn initial_step<T: Tableau, const N: usize, F>(
    opts: &Options,
    f: &mut F,
    t0: f64,
    y0: &SVector<f64, N>,
    f0: &SVector<f64, N>,
    span: f64,
) -> f64
where
    F: FnMut(f64, &SVector<f64, N>) -> SVector<f64, N>,
{
    let (mut dnf, mut dny) = (0.0, 0.0);
    for i in 0..N {
        let sk = opts.atol + opts.rtol * y0[i].abs();
        dnf += (f0[i] / sk).powi(2);
        dny += (y0[i] / sk).powi(2);
    }
    let h_cap = opts.h_max.min(span);
    let mut h = if dnf <= 1e-10 || dny <= 1e-10 { 1e-6 } else { (dny / dnf).sqrt() * 0.01 };
    h = h.min(h_cap);
    let y1 = y0 + f0 * h;
    let f1 = f(t0 + h, &y1);
    let mut der2 = 0.0;
    for i in 0..N {
        let sk = opts.atol + opts.rtol * y0[i].abs();
        der2 += ((f1[i] - f0[i]) / sk).powi(2);
    }
    let der2 = der2.sqrt() / h;
    let der12 = der2.max(dnf.sqrt());
    let h1 = if der12 <= 1e-15 { (h * 1e-3).max(1e-6) } else { exp_ctrl(T::INV_ORDER * ln_ctrl(0.01 / der12)) };
    (100.0 * h).min(h1).min(h_cap)
}

/// What sees each accepted step of [`Solver::integrate_segment`]: `Break(status)` ends
/// the solve there with that status.
pub type Observer<'a, const N: usize> = dyn FnMut(&Step<'_, N>) -> ControlFlow<Status> + 'a;

/// The FSAL stage of a segment's last step: f (the state's rate) at the step's end `t`
/// (s; t + h, which can be an ulp off the segment's end), evaluated with that
/// segment's force.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Fsal<const N: usize> {
    pub t: f64,
    pub f: SVector<f64, N>,
}

/// The scalar integrator with pair T: the state that survives between segments
/// (counters and the controller memory: the lane engine's step control with one lane).
#[derive(Debug, Clone)]
pub struct Solver<T: Tableau> {
    pub opts: Options,
    control: LaneControl<1>,
    pair: PhantomData<T>,
}

/// The scalar DOPRI5: the reference the lane engine equals bit for bit.
pub type Dopri5 = Solver<crate::method::tableau::Dopri5>;
/// The scalar DOP853.
pub type Dop853 = Solver<crate::method::tableau::Dop853>;

/// Scalar integrators made ([`Solver::new`]): the references' (`solve::simulate::solve_scalar`,
/// `solve::cycle::solve_cycle`); production solves, fixed-rate and cycling, run on the lane
/// engine's step control, so only tests and benches move it.
static SCALAR_INTEGRATORS: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);

/// How many scalar integrators ([`Solver`]) this process has made.
pub fn scalar_integrators() -> u64 {
    SCALAR_INTEGRATORS.load(std::sync::atomic::Ordering::Relaxed)
}

impl<T: Tableau> Solver<T> {
    pub fn new(opts: Options) -> Self {
        SCALAR_INTEGRATORS.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        let mut control = LaneControl::default();
        control.reset(0, opts.h_max);
        Solver { opts, control, pair: PhantomData }
    }

    /// The controller's proposed next step (s), see [`LaneControl::proposed`].
    pub fn proposed_step(&self) -> f64 {
        self.control.proposed(0)
    }

    /// The last segment's first accepted step (s) and whether attempts before it were
    /// rejected, see [`crate::solve::walk::SegmentWalk::learn`].
    pub fn first_step(&self) -> (f64, bool) {
        self.control.first_step(0)
    }

    /// Work counters over all segments so far.
    pub fn stats(&self) -> Stats {
        self.control.stats(0)
    }

    /// Integrate dy/dt = f(t, y) from `t0` to exactly `t1` on a smooth segment.
    ///
    /// `y` holds the state at `t0` on entry and at the end reached on return. `h0`
    /// is the first step to try (s); `None` computes one with [`initial_step`].
    /// `observer`, if given, sees every accepted step with its dense output (for
    /// DOP853 that costs three more evaluations of f per step, counted in nfev), and
    /// may end the solve there with a status of its own (`Break(status)`, the state left
    /// at the step's start).
    pub fn integrate_segment<const N: usize, F>(
        &mut self,
        f: F,
        t0: f64,
        t1: f64,
        y: &mut SVector<f64, N>,
        h0: Option<f64>,
        observer: Option<&mut Observer<'_, N>>,
    ) -> (Status, f64)
    where
        F: FnMut(f64, &SVector<f64, N>) -> SVector<f64, N>,
    {
        self.integrate_segment_carried(f, t0, t1, y, &mut None, h0, observer)
    }

    /// [`Solver::integrate_segment`] with the FSAL stage carried over segments: `carry`
    /// holds, on entry, f(t0, y) to start from instead of evaluating it (the caller
    /// vouches for it, see [`crate::solve::walk::fsal_carries`]) or None, and on return
    /// the FSAL stage of the step that ended the segment (None if none did).
    #[allow(clippy::too_many_arguments)]
    pub fn integrate_segment_carried<const N: usize, F>(
        &mut self,
        mut f: F,
        t0: f64,
        t1: f64,
        y: &mut SVector<f64, N>,
        carry: &mut Option<Fsal<N>>,
        h0: Option<f64>,
        mut observer: Option<&mut Observer<'_, N>>,
    ) -> (Status, f64)
    where
        F: FnMut(f64, &SVector<f64, N>) -> SVector<f64, N>,
    {
        let mut k = T::stages(SVector::<f64, N>::zeros());
        let k = k.as_mut();
        if !self.start_segment(&mut f, t0, t1, y, k, carry, h0) {
            return (Status::Success, t0);
        }
        loop {
            let (t, h) = match self.next_attempt() {
                Ok(at) => at,
                Err(failed) => return failed,
            };
            for s in 1..T::S {
                let y_stage = stage_input::<T, _>(y, k, s, &h);
                k[s] = f(T::stage_time(s, t, h), &y_stage);
            }
            if let Some(end) = self.judge_attempt(&mut f, (t, h), y, k, carry, observer.as_deref_mut()) {
                return end;
            }
        }
    }

    /// [`Solver::integrate_segment_carried`]'s start: `k[0]` carried or f(t0, y), and the
    /// first step ([`start_lane`]). False for an empty segment (t1 <= t0: it ends at t0).
    #[allow(clippy::too_many_arguments)]
    fn start_segment<const N: usize, F>(
        &mut self,
        f: &mut F,
        t0: f64,
        t1: f64,
        y: &SVector<f64, N>,
        k: &mut [SVector<f64, N>],
        carry: &mut Option<Fsal<N>>,
        h0: Option<f64>,
    ) -> bool
    where
        F: FnMut(f64, &SVector<f64, N>) -> SVector<f64, N>,
    {
        if t1 - t0 <= 0.0 {
            return false;
        }
        let carried = carry.take().map(|fsal| fsal.f);
        k[0] = start_lane::<T, N, 1, F>(&mut self.control, 0, &self.opts, f, (t0, t1), y, carried, h0);
        true
    }

    /// The next attempt's time and step (s, s), or why there is none (too many steps, a
    /// step below the time's resolution) and where.
    fn next_attempt(&mut self) -> Result<(f64, f64), (Status, f64)> {
        let ctl = &mut self.control;
        let attempt = ctl.before_attempt(&[true], self.opts.max_steps);
        if let Some((_, status)) = attempt.failures().next() {
            return Err((status, ctl.t[0]));
        }
        Ok((ctl.t[0], ctl.h[0]))
    }

    /// The attempt `(t, h)` judged once its stages `k[1..]` are in: the error ratio and the
    /// step control's verdict; an accepted step is checked, observed and taken (`y`, the
    /// FSAL slot). `Some` when the segment is over: its end reached (the FSAL stage then in
    /// `carry`), a non-finite state, or the observer's stop (the state left at the step's
    /// start), each with the time; `None` to attempt again.
    fn judge_attempt<const N: usize, F>(
        &mut self,
        f: &mut F,
        (t, h): (f64, f64),
        y: &mut SVector<f64, N>,
        k: &mut [SVector<f64, N>],
        carry: &mut Option<Fsal<N>>,
        observer: Option<&mut Observer<'_, N>>,
    ) -> Option<(Status, f64)>
    where
        F: FnMut(f64, &SVector<f64, N>) -> SVector<f64, N>,
    {
        let ctl = &mut self.control;
        let last = T::S - 1;
        ctl.add_lane_evaluations(0, last as u64);
        // y_new is the last slot's input (the FSAL row of A); rebuild it once more.
        let y_new = solution::<T, _>(y, k, &h);
        let err = [error_ratio::<T, N>(|j, c| k[j][c], y, &y_new, h, &self.opts)];
        let fac = Factors::of::<T>(&err, ctl.ln_facold());
        let ends_segment = ctl.ends_segment() != 0;
        let ([accepted], [t_new]) = ctl.judge::<T>(&err, &fac, &[true]);
        if !accepted {
            return None;
        }
        if !y_new.iter().all(|v| v.is_finite()) {
            return Some((Status::NonFiniteState, t));
        }
        if let Some(obs) = observer {
            if let ControlFlow::Break(status) = obs(&Step::new::<T>(t, t_new, y, &y_new, k, &mut *f)) {
                return Some((status, t));
            }
            ctl.add_lane_evaluations(0, T::DENSE_EXTRA);
        }
        *y = y_new;
        k[0] = k[last];
        ctl.advance(&[true], &[t_new]);
        if ends_segment {
            *carry = Some(Fsal { t: T::stage_time(last, t, h), f: k[0] });
            return Some((Status::Success, t_new));
        }
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::method::tableau::{Dop853 as P853, Dopri5 as P5, DOPRI5_E};
    use nalgebra::{Vector1, Vector2};

    #[test]
    fn dopri5_tableau_identities() {
        let (a, b, c, e) = (P5::A, P5::B, P5::C, DOPRI5_E);
        // Order conditions of the 5th-order weights up to order 5 (quadrature part).
        for q in 1..=5 {
            let s: f64 = (0..7).map(|i| b[i] * c[i].powi(q - 1)).sum();
            assert!((s - 1.0 / q as f64).abs() < 1e-14, "sum b c^{} = {s}", q - 1);
        }
        // b_hat = b - e is 4th order: quadrature to order 4, not 5.
        for q in 1..=4 {
            let s: f64 = (0..7).map(|i| (b[i] - e[i]) * c[i].powi(q - 1)).sum();
            assert!((s - 1.0 / q as f64).abs() < 1e-14);
        }
        let s5: f64 = (0..7).map(|i| (b[i] - e[i]) * c[i].powi(4)).sum();
        assert!((s5 - 0.2).abs() > 1e-6);
        // sum_ij b_i a_ij c_j = 1/6 (a tree condition of order 3).
        let s: f64 = (0..7).map(|i| b[i] * (0..6).map(|j| a[i][j] * c[j]).sum::<f64>()).sum();
        assert!((s - 1.0 / 6.0).abs() < 1e-14);
        // E sums to zero (both weight sets sum to 1).
        assert!(e.iter().sum::<f64>().abs() < 1e-16);
    }

    fn oscillator(t: f64, y: &Vector2<f64>) -> Vector2<f64> {
        Vector2::new(y[1], -y[0] * (1.0 + 0.5 * t.sin()))
    }

    /// Fixed-step global error at t = 1 on a smooth time-varying oscillator.
    fn fixed_step_error<T: Tableau>(n: usize) -> f64 {
        let fixed = |h: f64| Options { rtol: 1e3, atol: 1e3, max_steps: 10_000_000, h_max: h, ..Options::default() };
        let mut solver = Solver::<T>::new(fixed(1.0 / n as f64));
        let mut y = Vector2::new(1.0, 0.0);
        let (st, _) = solver.integrate_segment(oscillator, 0.0, 1.0, &mut y, Some(1.0 / n as f64), None);
        assert_eq!(st, Status::Success);
        assert_eq!(solver.stats().naccepted, n as u64, "fixed steps");
        // Reference: the 8th-order pair with a much finer step.
        let mut fine = Dop853::new(fixed(1.0 / 400.0));
        let mut yr = Vector2::new(1.0, 0.0);
        fine.integrate_segment(oscillator, 0.0, 1.0, &mut yr, Some(1.0 / 400.0), None);
        (y - yr).norm()
    }

    #[test]
    fn observed_orders_are_five_and_eight() {
        let order = |e1: f64, e2: f64| (e1 / e2).log2();
        let o5 = order(fixed_step_error::<P5>(10), fixed_step_error::<P5>(20));
        assert!((o5 - 5.0).abs() < 0.3, "DOPRI5 observed order {o5}");
        let o8 = order(fixed_step_error::<P853>(4), fixed_step_error::<P853>(8));
        assert!((o8 - 8.0).abs() < 0.4, "DOP853 observed order {o8}");
    }

    fn exponential_to_tolerance<T: Tableau>() {
        for rtol in [1e-4, 1e-7, 1e-10] {
            let mut solver = Solver::<T>::new(Options { rtol, atol: 1e-14, ..Options::default() });
            let mut y = Vector1::new(1.0);
            let mut worst_dense: f64 = 0.0;
            let mut ends: f64 = 0.0;
            let mut obs = |s: &Step<'_, 1>| {
                for q in [0.25, 0.5, 0.8] {
                    let tm = s.t_old + q * (s.t_new - s.t_old);
                    let err = (s.eval(tm)[0] - (-tm).exp()).abs() / (-tm).exp();
                    worst_dense = worst_dense.max(err);
                }
                // The interpolant meets the step's ends.
                ends = ends.max((s.eval(s.t_old) - s.y_old).norm()).max((s.eval(s.t_new) - s.y_new).norm());
                ControlFlow::Continue(())
            };
            let (st, t) = solver.integrate_segment(|_t, y: &Vector1<f64>| -*y, 0.0, 5.0, &mut y, None, Some(&mut obs));
            assert_eq!(st, Status::Success);
            assert_eq!(t, 5.0);
            let rel = (y[0] - (-5.0f64).exp()).abs() / (-5.0f64).exp();
            // Global error is a modest multiple of rtol, never orders of magnitude off.
            assert!(rel < 20.0 * rtol && rel > 1e-4 * rtol, "{} rtol {rtol}: rel err {rel}", T::NAME);
            assert!(worst_dense < 50.0 * rtol, "{} dense output error {worst_dense}", T::NAME);
            assert!(ends < 1e-15, "{} interpolant at the ends off by {ends}", T::NAME);
        }
    }

    #[test]
    fn exponential_to_tolerance_and_dense_output_tracks_it() {
        exponential_to_tolerance::<P5>();
        exponential_to_tolerance::<P853>();
    }

    fn peak_of_a_sine<T: Tableau>(rtol: f64) -> (f64, usize) {
        // x = sin t: its maximum 1 where v = cos t turns from + to -, at t = pi/2.
        let mut solver = Solver::<T>::new(Options { rtol, atol: rtol * 1e-3, ..Options::default() });
        let mut y = Vector2::new(0.0, 1.0);
        let (mut peak, mut found) = (f64::NAN, 0);
        let mut obs = |s: &Step<'_, 2>| {
            if s.y_old[1] > 0.0 && s.y_new[1] <= 0.0 {
                peak = s.extremum(0, 1);
                found += 1;
            }
            ControlFlow::Continue(())
        };
        let f = |_t: f64, y: &Vector2<f64>| Vector2::new(y[1], -y[0]);
        solver.integrate_segment(f, 0.0, 3.0, &mut y, None, Some(&mut obs));
        (peak, found)
    }

    #[test]
    fn the_peak_search_finds_the_extremum_on_the_dense_output() {
        for rtol in [1e-5, 1e-9] {
            for (name, (peak, found)) in
                [("DOPRI5", peak_of_a_sine::<P5>(rtol)), ("DOP853", peak_of_a_sine::<P853>(rtol))]
            {
                assert_eq!(found, 1, "{name}");
                assert!((peak - 1.0).abs() < 10.0 * rtol, "{name} rtol {rtol}: peak {peak}");
            }
        }
    }

    #[test]
    fn dop853_takes_fewer_steps_at_tight_tolerance() {
        // The reason for the 8th-order pair: at rtol 1e-10 it needs far fewer steps (and
        // evaluations) than DOPRI5 on a smooth problem, for the same accuracy.
        let run = |m: Method| {
            let opts = Options { rtol: 1e-10, atol: 1e-12, ..Options::default() };
            let mut y = Vector2::new(1.0, 0.0);
            let stats = match m {
                Method::Dopri5 => {
                    let mut s = Dopri5::new(opts);
                    s.integrate_segment(oscillator, 0.0, 10.0, &mut y, None, None);
                    s.stats()
                }
                Method::Dop853 => {
                    let mut s = Dop853::new(opts);
                    s.integrate_segment(oscillator, 0.0, 10.0, &mut y, None, None);
                    s.stats()
                }
            };
            (y, stats)
        };
        let (y5, s5) = run(Method::Dopri5);
        let (y8, s8) = run(Method::Dop853);
        assert!((y5 - y8).norm() < 1e-8, "the pairs disagree: {y5} vs {y8}");
        assert!(s8.nfev * 2 < s5.nfev, "DOP853 nfev {} vs DOPRI5 {}", s8.nfev, s5.nfev);
    }

    #[test]
    fn error_estimate_bounds_local_error() {
        // One step from a known state: the embedded estimate |h sum e_i k_i| must be of
        // the size of the true local error of the 4th-order solution (it *is* that error
        // up to O(h^6)), and bound the 5th-order solution's error.
        let (a, b, c, e) = (P5::A, P5::B, P5::C, DOPRI5_E);
        let f = |_t: f64, y: &Vector1<f64>| Vector1::new(y[0] * y[0]);
        for h in [0.1, 0.05, 0.025] {
            let y0 = Vector1::new(1.0);
            let exact = 1.0 / (1.0 - h);
            let mut k = [Vector1::zeros(); 7];
            k[0] = f(0.0, &y0);
            for s in 1..7 {
                let mut ys = y0;
                for j in 0..s {
                    ys += k[j] * (a[s][j] * h);
                }
                k[s] = f(c[s] * h, &ys);
            }
            let y5: f64 = y0[0] + h * (0..7).map(|i| b[i] * k[i][0]).sum::<f64>();
            let y4: f64 = y0[0] + h * (0..7).map(|i| (b[i] - e[i]) * k[i][0]).sum::<f64>();
            let est = (h * (0..7).map(|i| e[i] * k[i][0]).sum::<f64>()).abs();
            let err4 = (y4 - exact).abs();
            let err5 = (y5 - exact).abs();
            assert!(err5 < est, "h {h}: 5th-order error {err5} >= estimate {est}");
            assert!((est / err4 - 1.0).abs() < 0.5, "h {h}: estimate {est} vs 4th-order error {err4}");
        }
    }

    #[test]
    fn dop853_error_ratio_shrinks_like_h_to_the_eighth() {
        // Hairer's blended estimate |h| e5^2 / sqrt(e5^2 + 0.01 e3^2) behaves like the
        // 5th-order part e5 ~ h^8 (e3 ~ h^4 only scales it) for small h.
        let f = |_t: f64, y: &Vector1<f64>| Vector1::new(y[0] * y[0]);
        let opts = Options { rtol: 0.0, atol: 1.0, ..Options::default() };
        let ratio = |h: f64| {
            let y0 = Vector1::new(1.0);
            let mut k = [Vector1::zeros(); 13];
            k[0] = f(0.0, &y0);
            for s in 1..13 {
                let mut ys = y0;
                for j in 0..s {
                    ys += k[j] * (P853::A[s][j] * h);
                }
                k[s] = f(P853::C[s] * h, &ys);
            }
            let y_new = Vector1::new(y0[0] + h * (0..12).map(|i| P853::B[i] * k[i][0]).sum::<f64>());
            let exact = 1.0 / (1.0 - h);
            assert!((y_new[0] - exact).abs() < 1e3 * h.powi(9), "h {h}: local error {}", (y_new[0] - exact).abs());
            error_ratio::<P853, 1>(|j, c| k[j][c], &y0, &y_new, h, &opts)
        };
        let slope = (ratio(0.04) / ratio(0.02)).log2();
        assert!((slope - 8.0).abs() < 0.6, "error ratio slope {slope}");
    }

    #[test]
    fn max_steps_and_non_finite_are_reported() {
        let mut solver = Dopri5::new(Options { max_steps: 5, ..Options::default() });
        let mut y = Vector1::new(1.0);
        let (st, _) = solver.integrate_segment(
            |t: f64, _y: &Vector1<f64>| Vector1::new((50.0 * t).cos()),
            0.0,
            100.0,
            &mut y,
            None,
            None,
        );
        assert_eq!(st, Status::MaxStepsReached);
        // Finite-time blow-up y' = y^2 from y = 1 at t = 1, for both pairs.
        let blow_up = |_t: f64, y: &Vector1<f64>| Vector1::new(y[0] * y[0]);
        let opts = Options { max_steps: 1_000_000, ..Options::default() };
        let mut y = Vector1::new(1.0);
        let (st, t) = Dopri5::new(opts).integrate_segment(blow_up, 0.0, 2.0, &mut y, None, None);
        assert_ne!(st, Status::Success);
        assert!(t < 1.001 && t > 0.99, "DOPRI5 stopped at {t}");
        let mut y = Vector1::new(1.0);
        let (st, t) = Dop853::new(opts).integrate_segment(blow_up, 0.0, 2.0, &mut y, None, None);
        assert_ne!(st, Status::Success);
        assert!(t < 1.001 && t > 0.99, "DOP853 stopped at {t}");
    }
}
