//! The only module that knows Python: thin PyO3 wrappers over the pure core.
//! Inputs are borrowed numpy views; the GIL is released around every solve.

use std::panic::AssertUnwindSafe;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{channel, RecvTimeoutError};
use std::time::{Duration, Instant};

use numpy::{IntoPyArray, PyArray1, PyArrayMethods, PyReadonlyArray1, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::exceptions::PyRuntimeError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use nalgebra::SVector;

use crate::batch::{check_t_eval, run_batch_until, BatchInput, BatchOutput, RowModel, N_BURST_COLS};
use crate::error::{checked_len, try_filled, CoreError};
use crate::excitation::{Burst, PulseShape, Table};
use crate::gravity::Gravity;
use crate::model::{ManGun, Summary, N_STATE};
use crate::params::{Params, PARAM_NAMES};
use crate::pool;
use crate::rk::{Method, Options, Stats, Status};
use crate::simulate::{check_burst_fits, solve_into_polled};
use crate::solution::SolveConfig;
use crate::spatial::{Spatial, SpatialParams, SpatialSummary, N_SPATIAL, YAW_PARAM_NAMES};
use crate::system::Model;

// The exceptions are Python classes (shoulderfire/errors.py), so that they pickle
// and can subclass TypeError and MemoryError too.
pyo3::import_exception!(shoulderfire.errors, InputError);
pyo3::import_exception!(shoulderfire.errors, InputTooLargeError);

/// How often a waiting solve checks for Ctrl-C.
const SIGNAL_POLL: Duration = Duration::from_millis(20);

/// Run `f`, turning a Rust panic (a bug) into a Python RuntimeError instead of
/// pyo3's PanicException, which `except Exception` would not catch.
fn guard_panics<T>(f: impl FnOnce() -> T) -> PyResult<T> {
    std::panic::catch_unwind(AssertUnwindSafe(f)).map_err(|payload| {
        let msg = payload
            .downcast_ref::<&str>()
            .map(|s| s.to_string())
            .or_else(|| payload.downcast_ref::<String>().cloned())
            .unwrap_or_else(|| "unknown panic".into());
        PyRuntimeError::new_err(format!("internal error in the shoulderfire core (please report): {msg}"))
    })
}

/// Run `job` on `pool` with the GIL released while this thread waits, checking for
/// Ctrl-C (and other signal handlers' exceptions) every [`SIGNAL_POLL`]; on one, `stop`
/// is set, the job winds down within microseconds and the handler's error is returned.
fn run_interruptible<T: Send>(
    py: Python<'_>,
    pool: &rayon::ThreadPool,
    job: impl FnOnce(&AtomicBool) -> T + Send,
) -> PyResult<T> {
    let stop = AtomicBool::new(false);
    let (result, signal) = py.detach(|| {
        let (tx, rx) = channel();
        let mut signal: Option<PyErr> = None;
        let stop = &stop;
        let result = pool.in_place_scope(|scope| {
            scope.spawn(move |_| {
                let _ = tx.send(guard_panics(|| job(stop)));
            });
            loop {
                match rx.recv_timeout(SIGNAL_POLL) {
                    Ok(r) => return r,
                    Err(RecvTimeoutError::Disconnected) => {
                        return Err(PyRuntimeError::new_err("internal error: a batch worker vanished"))
                    }
                    Err(RecvTimeoutError::Timeout) if signal.is_none() => {
                        if let Err(e) = Python::attach(|py| py.check_signals()) {
                            stop.store(true, Ordering::Relaxed);
                            signal = Some(e);
                        }
                    }
                    Err(RecvTimeoutError::Timeout) => {}
                }
            }
        });
        (result, signal)
    });
    match signal {
        Some(e) => Err(e),
        None => result,
    }
}

/// For the test suite only: panic inside the core, directly or inside a rayon
/// batch, to check that a panic surfaces as a Python RuntimeError.
#[pyfunction]
fn _panic_for_tests(py: Python<'_>, in_parallel: bool) -> PyResult<()> {
    py.detach(|| {
        guard_panics(|| {
            if in_parallel {
                use rayon::prelude::*;
                pool::pool(None).expect("default pool").install(|| {
                    (0..64).into_par_iter().for_each(|i| {
                        if i == 37 {
                            panic!("deliberate test panic in row {i}");
                        }
                    })
                });
            } else {
                panic!("deliberate test panic");
            }
        })
    })
}

impl From<CoreError> for PyErr {
    fn from(e: CoreError) -> PyErr {
        match e {
            CoreError::TooLarge(_) => InputTooLargeError::new_err(e.to_string()),
            _ => InputError::new_err(e.to_string()),
        }
    }
}

/// A validated burst, built once per Python `Burst` and shared by every call.
#[pyclass(frozen, module = "shoulderfire._core")]
#[derive(Clone)]
pub struct CoreBurst {
    inner: Burst,
}

fn shape_from_name(
    shape: &str,
    table_t: Option<PyReadonlyArray1<'_, f64>>,
    table_f: Option<PyReadonlyArray1<'_, f64>>,
) -> PyResult<PulseShape> {
    Ok(match shape {
        "rectangular" => PulseShape::Rectangular,
        "half-sine" => PulseShape::HalfSine,
        "triangular" => PulseShape::Triangular,
        "bore-exp" => PulseShape::BoreExp,
        "tabulated" => {
            let (Some(t), Some(f)) = (table_t, table_f) else {
                return Err(InputError::new_err("shape 'tabulated' needs `table_t` and `table_f`"));
            };
            let (t, f) = (t.as_array().to_vec(), f.as_array().to_vec());
            PulseShape::Tabulated(std::sync::Arc::new(Table::new(&t, &f)?.0))
        }
        other => {
            let list: Vec<String> = PulseShape::NAMES.iter().map(|n| format!("'{n}'")).collect();
            return Err(InputError::new_err(format!("`shape` must be one of {}, got {other:?}", list.join(", "))));
        }
    })
}

#[pymethods]
impl CoreBurst {
    #[new]
    #[pyo3(signature = (shape, rounds, impulse, duration, rate_rpm, barrel_time, table_t=None, table_f=None))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        shape: &str,
        rounds: i64,
        impulse: f64,
        duration: f64,
        rate_rpm: f64,
        barrel_time: f64,
        table_t: Option<PyReadonlyArray1<'_, f64>>,
        table_f: Option<PyReadonlyArray1<'_, f64>>,
    ) -> PyResult<Self> {
        if rounds < 1 {
            return Err(CoreError::value("rounds", rounds as f64, ">= 1").into());
        }
        let inner = Burst {
            rounds: rounds as usize,
            rate_rpm,
            impulse,
            duration,
            barrel_time,
            shape: shape_from_name(shape, table_t, table_f)?,
        };
        inner.validate()?;
        Ok(CoreBurst { inner })
    }

    /// Every breakpoint in [0, t_end] (s): pulse starts, ends, kinks, table knots.
    fn breakpoints<'py>(&self, py: Python<'py>, t_end: f64) -> PyResult<Bound<'py, PyArray1<f64>>> {
        crate::error::positive("t_end", t_end)?;
        Ok(self.inner.breakpoints(t_end)?.into_pyarray(py))
    }

    /// F(t) (N) at the times `t` (s), right-continuous at pulse edges.
    fn force<'py>(
        &self,
        py: Python<'py>,
        t: PyReadonlyArray1<'_, f64>,
        t_end: f64,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        crate::error::positive("t_end", t_end)?;
        let t = t.as_array().to_vec();
        let burst = &self.inner;
        let f = py.detach(|| burst.force_many(&t, t_end))?;
        Ok(f.into_pyarray(py))
    }
}

/// The options of a solve, given once by keyword and validated (`shoulderfire.simulation`
/// builds one per call): both solve functions take this object, not six positional values.
#[pyclass(frozen, module = "shoulderfire._core")]
pub struct SolverOptions {
    cfg: SolveConfig,
}

#[pymethods]
impl SolverOptions {
    #[new]
    #[pyo3(signature = (*, t_end, rtol, atol, max_steps, gravity, method))]
    fn new(t_end: f64, rtol: f64, atol: f64, max_steps: i64, gravity: &str, method: &str) -> PyResult<Self> {
        Ok(SolverOptions { cfg: config(t_end, rtol, atol, max_steps, gravity, method)? })
    }

    /// End of the simulation (s).
    #[getter]
    fn t_end(&self) -> f64 {
        self.cfg.t_end
    }
}

fn config(t_end: f64, rtol: f64, atol: f64, max_steps: i64, gravity: &str, method: &str) -> PyResult<SolveConfig> {
    if max_steps < 1 {
        return Err(CoreError::InvalidInput(format!("`max_steps` must be >= 1, got {max_steps}")).into());
    }
    let cfg = SolveConfig {
        t_end,
        gravity: Gravity::from_name(gravity)?,
        opts: Options {
            rtol,
            atol,
            max_steps: max_steps as u64,
            method: Method::from_name(method)?,
            ..Options::default()
        },
    };
    cfg.validate()?;
    Ok(cfg)
}

/// A contiguous copy only when numpy hands a strided view.
fn contiguous(a: &PyReadonlyArray2<'_, f64>) -> Vec<f64> {
    a.as_array().iter().copied().collect()
}

/// A named scalar output of a report and how to read it.
type Scalar<S> = (&'static str, fn(&S) -> f64);

/// What the binding reads of a model's per-solve report.
trait Report: Copy + Send + 'static {
    /// The scalar outputs, by their Python names.
    const SCALARS: &'static [Scalar<Self>];
    fn y_end(&self) -> &[f64];
    fn stats(&self) -> Stats;
    fn status(&self) -> Status;
    fn t_reached(&self) -> f64;
    /// (peak shoulder force N, its time s, impulse N s), the energy each damper
    /// dissipated (J) and the stored energy (J).
    fn load_values(&self) -> ([f64; 3], &[f64], f64);
    /// Its dampers (C1, C2, and C3 for the spatial model).
    const DAMPERS: usize;
}

/// The accessors of [`Report`] for a summary with the fields of the same names.
macro_rules! report_fields {
    () => {
        fn y_end(&self) -> &[f64] {
            &self.y_end
        }
        fn stats(&self) -> Stats {
            self.stats
        }
        fn status(&self) -> Status {
            self.status
        }
        fn t_reached(&self) -> f64 {
            self.t_reached
        }
        fn load_values(&self) -> ([f64; 3], &[f64], f64) {
            let l = &self.loads;
            ([l.peak_force, l.t_peak, l.impulse], &l.dissipated, self.energy_stored)
        }
    };
}

/// The load columns every model reports (see [`crate::loads`]), after its own scalars.
const LOAD_NAMES: [&str; 3] = ["peak_shoulder_force", "shoulder_force_time", "shoulder_impulse"];
/// The dissipated energy of damper C1, C2, C3.
const DAMPER_NAMES: [&str; 3] = ["dissipated_recoil", "dissipated_pitch", "dissipated_yaw"];

impl Report for Summary {
    const DAMPERS: usize = 2;
    const SCALARS: &'static [Scalar<Self>] =
        &[("theta_end", |s| s.theta_end), ("peak_recoil", |s| s.peak_recoil), ("peak_pitch", |s| s.peak_pitch)];
    report_fields!();
}

impl Report for SpatialSummary {
    const DAMPERS: usize = 3;
    const SCALARS: &'static [Scalar<Self>] = &[
        ("theta_end", |s| s.theta_end),
        ("psi_end", |s| s.psi_end),
        ("peak_recoil", |s| s.peak_recoil),
        ("peak_pitch", |s| s.peak_pitch),
        ("peak_yaw", |s| s.peak_yaw),
    ];
    report_fields!();
}

/// The status text of a solve, with the time it stopped at if it failed.
fn status_message(status: Status, t_reached: f64) -> String {
    match status {
        Status::Success => status.message().to_string(),
        other => format!("{} (stopped at t = {t_reached} s)", other.message()),
    }
}

fn summary_dict<'py, S: Report>(py: Python<'py>, d: &Bound<'py, PyDict>, s: &[S], n_state: usize) -> PyResult<()> {
    for (name, get) in S::SCALARS {
        d.set_item(*name, s.iter().map(get).collect::<Vec<f64>>().into_pyarray(py))?;
    }
    for (i, name) in LOAD_NAMES.iter().enumerate() {
        d.set_item(*name, s.iter().map(|r| r.load_values().0[i]).collect::<Vec<f64>>().into_pyarray(py))?;
    }
    for (i, name) in DAMPER_NAMES.iter().enumerate().take(S::DAMPERS) {
        d.set_item(*name, s.iter().map(|r| r.load_values().1[i]).collect::<Vec<f64>>().into_pyarray(py))?;
    }
    d.set_item("energy_stored", s.iter().map(|r| r.load_values().2).collect::<Vec<f64>>().into_pyarray(py))?;
    d.set_item("t_reached", s.iter().map(S::t_reached).collect::<Vec<f64>>().into_pyarray(py))?;
    let y: Vec<f64> = s.iter().flat_map(|s| s.y_end().iter().copied()).collect();
    d.set_item("y_end", y.into_pyarray(py).reshape([s.len(), n_state])?)?;
    let icol = |f: fn(&Stats) -> u64| s.iter().map(|s| f(&s.stats())).collect::<Vec<u64>>().into_pyarray(py);
    d.set_item("nfev", icol(|s| s.nfev))?;
    d.set_item("nsteps", icol(|s| s.nsteps))?;
    d.set_item("nrejected", icol(|s| s.nrejected))?;
    d.set_item("status", s.iter().map(|s| s.status() as i8).collect::<Vec<i8>>().into_pyarray(py))?;
    Ok(())
}

/// Put the shot values (rows x rounds x W, W = 1 or 2) into the dict: `shot_angles`
/// the vertical angle (the planar shot angle), `shot_angles_h` the horizontal one.
fn shots_dict<'py>(
    py: Python<'py>,
    d: &Bound<'py, PyDict>,
    shots: Vec<f64>,
    shape: &[usize],
    w: usize,
) -> PyResult<()> {
    if w == 1 {
        d.set_item("shot_angles", shots.into_pyarray(py).reshape(shape)?)?;
    } else {
        let h: Vec<f64> = shots.iter().step_by(w).copied().collect();
        let v: Vec<f64> = shots.iter().skip(1).step_by(w).copied().collect();
        d.set_item("shot_angles", v.into_pyarray(py).reshape(shape)?)?;
        d.set_item("shot_angles_h", h.into_pyarray(py).reshape(shape)?)?;
    }
    Ok(())
}

/// The models the binding solves, by their Python names.
#[derive(Clone, Copy, PartialEq, Eq)]
enum ModelName {
    Planar,
    Spatial,
}

impl ModelName {
    /// Every model and its name, the one list (exported as `MODELS`).
    const ALL: [(ModelName, &'static str); 2] = [(ModelName::Planar, "planar"), (ModelName::Spatial, "spatial")];

    fn parse(name: &str) -> PyResult<Self> {
        Ok(crate::error::choose("model", name, &Self::ALL)?)
    }

    fn param_names(self) -> Vec<&'static str> {
        match self {
            ModelName::Planar => PARAM_NAMES.to_vec(),
            ModelName::Spatial => PARAM_NAMES.iter().chain(YAW_PARAM_NAMES.iter()).copied().collect(),
        }
    }
}

/// Solve a validated batch of model `M` with the GIL released; the result dict.
fn batch_dict<'py, M: RowModel<N>, const N: usize>(
    py: Python<'py>,
    input: &BatchInput<'_>,
    threads: Option<usize>,
    row_offset: usize,
) -> PyResult<Bound<'py, PyDict>>
where
    M::Summary: Report,
{
    // Validate everything, then size the outputs (an impossible size is an error, not
    // an abort), then solve with the GIL released, checking for Ctrl-C meanwhile.
    let valid = input.validate::<M, N>().map_err(|e| e.offset_row(row_offset))?;
    let (n, rounds, w) = (valid.rows(), input.burst.rounds, M::SHOT_VALUES);
    let n_t = input.t_eval.map_or(0, <[f64]>::len);
    let pool = pool::pool(threads)?;
    let mut summaries = try_filled("the batch summaries", n, M::failed(Status::Success, 0.0, Stats::default()))?;
    let mut shots = try_filled("`shot_angles` (rows x rounds)", checked_len("`shot_angles`", &[n, rounds, w])?, 0.0)?;
    let mut samples = if n_t > 0 {
        try_filled("`samples` (rows x len(t_eval) x state size)", checked_len("`samples`", &[n, n_t, N])?, 0.0)?
    } else {
        Vec::new()
    };
    let done = run_interruptible(py, &pool, |stop| {
        let mut out = BatchOutput {
            summaries: &mut summaries,
            shot_angles: &mut shots,
            samples: (n_t > 0).then_some(&mut samples[..]),
        };
        run_batch_until(&valid, &mut out, stop)
    })??;
    if !done {
        // Only a signal stops a batch; its error was returned above.
        return Err(PyRuntimeError::new_err("internal error: the batch stopped without a signal"));
    }
    let d = PyDict::new(py);
    summary_dict(py, &d, &summaries, N)?;
    shots_dict(py, &d, shots, &[n, rounds], w)?;
    if input.t_eval.is_some() {
        d.set_item("samples", samples.into_pyarray(py).reshape([n, n_t, N])?)?;
    }
    Ok(d)
}

/// Solve N trajectories; see `shoulderfire.simulate_batch` for the Python-facing API.
/// `params` has the model's columns (`param_names(model)`). Row indices in error
/// messages start at `row_offset` (a chunk of a larger design).
#[pyfunction]
#[pyo3(signature = (params, burst, burst_rows, options, t_eval=None, threads=None, row_offset=0, model="planar"))]
#[allow(clippy::too_many_arguments)]
fn simulate_batch<'py>(
    py: Python<'py>,
    params: PyReadonlyArray2<'py, f64>,
    burst: &CoreBurst,
    burst_rows: Option<PyReadonlyArray2<'py, f64>>,
    options: &SolverOptions,
    t_eval: Option<PyReadonlyArray1<'py, f64>>,
    threads: Option<i64>,
    row_offset: usize,
    model: &str,
) -> PyResult<Bound<'py, PyDict>> {
    let model = ModelName::parse(model)?;
    let cfg = options.cfg;
    let threads = match threads {
        None => None,
        Some(k) if k >= 1 => Some(k as usize),
        Some(k) => return Err(CoreError::value("threads", k as f64, ">= 1").into()),
    };
    let shape = params.shape();
    let names = model.param_names();
    if shape[1] != names.len() {
        return Err(InputError::new_err(format!(
            "`params` needs {} columns ({}), got shape ({}, {})",
            names.len(),
            names.join(", "),
            shape[0],
            shape[1]
        )));
    }
    let n = shape[0];
    let p_owned;
    let p_slice = match params.as_slice() {
        Ok(s) => s,
        Err(_) => {
            p_owned = contiguous(&params);
            &p_owned
        }
    };
    let b_owned;
    let b_slice = match &burst_rows {
        None => None,
        Some(b) => {
            if b.shape() != [n, N_BURST_COLS] {
                return Err(InputError::new_err(format!(
                    "`burst_rows` needs shape ({n}, {N_BURST_COLS}), got {:?}",
                    b.shape()
                )));
            }
            b_owned = contiguous(b);
            Some(&b_owned[..])
        }
    };
    let t_owned = t_eval.as_ref().map(|t| t.as_array().to_vec());
    let input =
        BatchInput { params: p_slice, burst: &burst.inner, burst_rows: b_slice, cfg, t_eval: t_owned.as_deref() };
    match model {
        ModelName::Planar => batch_dict::<ManGun, N_STATE>(py, &input, threads, row_offset),
        ModelName::Spatial => batch_dict::<Spatial, N_SPATIAL>(py, &input, threads, row_offset),
    }
}

/// Append to `v` without the abort of a failed allocation; false if it failed.
fn try_push<T: Copy>(v: &mut Vec<T>, values: &[T]) -> bool {
    v.try_reserve(values.len()).is_ok() && {
        v.extend_from_slice(values);
        true
    }
}

/// Solve one trajectory of a validated model and keep it: the state at every accepted
/// step (or at `t_eval`), plus the summary outputs.
fn one_dict<'py, M: Model<N>, const N: usize>(
    py: Python<'py>,
    model: M,
    burst: &Burst,
    cfg: SolveConfig,
    t_eval: Option<Vec<f64>>,
) -> PyResult<Bound<'py, PyDict>>
where
    M::Summary: Report,
{
    check_burst_fits(burst, cfg.t_end)?;
    if let Some(t) = &t_eval {
        check_t_eval(t, cfg.t_end)?;
    }
    let (rounds, w) = (burst.rounds, M::SHOT_VALUES);
    let mut shots = try_filled("`shot_angles`", checked_len("`shot_angles`", &[rounds, w])?, 0.0)?;
    let mut samples = match &t_eval {
        Some(te) => try_filled("the samples at `t_eval`", checked_len("the samples", &[te.len(), N])?, 0.0)?,
        None => Vec::new(),
    };
    // On this thread: check for Ctrl-C every SIGNAL_POLL of work, and stop if the
    // kept trajectory cannot grow.
    let mut signal: Option<PyErr> = None;
    let (summary, t, y) = py.detach(|| {
        guard_panics(|| {
            let mut last_check = Instant::now();
            let mut t_out = vec![0.0];
            let mut y_out: Vec<f64> = model.initial_state().iter().copied().collect();
            let keep_all = t_eval.is_none();
            let oom = std::cell::Cell::new(false);
            let poll = || {
                if oom.get() {
                    return false;
                }
                if last_check.elapsed() < SIGNAL_POLL {
                    return true;
                }
                last_check = Instant::now();
                match Python::attach(|py| py.check_signals()) {
                    Ok(()) => true,
                    Err(e) => {
                        signal = Some(e);
                        false
                    }
                }
            };
            let sampled = t_eval.as_deref().map(|te| (te, &mut samples[..]));
            let summary = solve_into_polled(
                &model,
                burst,
                &cfg,
                &mut shots,
                sampled,
                |t, y: &SVector<f64, N>| {
                    if keep_all && !(try_push(&mut t_out, &[t]) && try_push(&mut y_out, y.as_slice())) {
                        oom.set(true);
                    }
                },
                poll,
            );
            (summary, t_out, y_out)
        })
    })?;
    if let Some(e) = signal {
        return Err(e);
    }
    let Some(summary) = summary else {
        return Err(CoreError::TooLarge(format!(
            "cannot keep every step of this trajectory in memory (out of memory after {} steps); \
             give `t_eval` to keep only chosen times",
            t.len()
        ))
        .into());
    };
    let (t, y) = match t_eval {
        Some(te) => (te, samples),
        None => (t, y),
    };
    let d = PyDict::new(py);
    summary_dict(py, &d, std::slice::from_ref(&summary), N)?;
    let n_t = t.len();
    d.set_item("t", t.into_pyarray(py))?;
    // (n, N) row-major; Python transposes to scipy's (N, n) view.
    d.set_item("y", y.into_pyarray(py).reshape([n_t, N])?)?;
    shots_dict(py, &d, shots, &[rounds], w)?;
    d.set_item("message", status_message(summary.status(), summary.t_reached()))?;
    Ok(d)
}

/// Solve one trajectory and keep it (see `shoulderfire.simulate`).
#[pyfunction]
#[pyo3(signature = (params, burst, options, t_eval=None, model="planar"))]
fn simulate_one<'py>(
    py: Python<'py>,
    params: PyReadonlyArray1<'py, f64>,
    burst: &CoreBurst,
    options: &SolverOptions,
    t_eval: Option<PyReadonlyArray1<'py, f64>>,
    model: &str,
) -> PyResult<Bound<'py, PyDict>> {
    let model = ModelName::parse(model)?;
    let cfg = options.cfg;
    let row = params.as_array().to_vec();
    let t_eval = t_eval.map(|t| t.as_array().to_vec());
    match model {
        ModelName::Planar => {
            let m = ManGun::from_valid(&Params::from_slice(&row)?, cfg.gravity);
            one_dict(py, m, &burst.inner, cfg, t_eval)
        }
        ModelName::Spatial => {
            let m = Spatial::from_valid(&SpatialParams::from_slice(&row)?, cfg.gravity);
            one_dict(py, m, &burst.inner, cfg, t_eval)
        }
    }
}

/// Raise InputError if a parameter row of `model` (`param_names(model)` order, SI) is invalid.
#[pyfunction]
#[pyo3(signature = (row, model="planar"))]
fn validate_params(row: PyReadonlyArray1<'_, f64>, model: &str) -> PyResult<()> {
    let row = row.as_array().to_vec();
    match ModelName::parse(model)? {
        ModelName::Planar => Params::from_slice(&row).map(|_| ()),
        ModelName::Spatial => SpatialParams::from_slice(&row).map(|_| ()),
    }?;
    Ok(())
}

/// dy/dt of `model` with parameter row `row` under gas force `force` (N) at state `y`:
/// the kernel's right-hand side, for checks against independent derivations.
#[pyfunction]
#[pyo3(signature = (row, force, y, gravity="compensated", model="planar"))]
fn rhs<'py>(
    py: Python<'py>,
    row: PyReadonlyArray1<'_, f64>,
    force: f64,
    y: PyReadonlyArray1<'_, f64>,
    gravity: &str,
    model: &str,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let (row, y) = (row.as_array().to_vec(), y.as_array().to_vec());
    let gravity = Gravity::from_name(gravity)?;
    crate::error::finite("force", force)?;
    let size_check = |n: usize| match y.len() == n {
        true => Ok(()),
        false => Err(InputError::new_err(format!("`y` needs {n} values, got {}", y.len()))),
    };
    let dy: Vec<f64> = match ModelName::parse(model)? {
        ModelName::Planar => {
            let m = ManGun::from_valid(&Params::from_slice(&row)?, gravity);
            size_check(N_STATE)?;
            Model::rhs(&m, force, &SVector::<f64, N_STATE>::from_column_slice(&y)).iter().copied().collect()
        }
        ModelName::Spatial => {
            let m = Spatial::from_valid(&SpatialParams::from_slice(&row)?, gravity);
            size_check(N_SPATIAL)?;
            Model::rhs(&m, force, &SVector::<f64, N_SPATIAL>::from_column_slice(&y)).iter().copied().collect()
        }
    };
    Ok(dy.into_pyarray(py))
}

/// The parameter columns of `model`, in batch-matrix order.
#[pyfunction]
fn param_names(model: &str) -> PyResult<Vec<&'static str>> {
    Ok(ModelName::parse(model)?.param_names())
}

/// The status messages by code, for the Python Status enum.
#[pyfunction]
fn status_messages() -> Vec<(u8, &'static str)> {
    [Status::Success, Status::MaxStepsReached, Status::StepSizeUnderflow, Status::NonFiniteState]
        .iter()
        .map(|s| (*s as u8, s.message()))
        .collect()
}

#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("InputError", m.py().get_type::<InputError>())?;
    m.add("PARAM_NAMES", PARAM_NAMES.to_vec())?;
    m.add("MAX_THREADS", pool::max_threads())?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("N_BURST_COLS", N_BURST_COLS)?;
    // The name lists and defaults, written once here for both sides of the boundary.
    m.add("GRAVITY_MODES", Gravity::ALL.iter().map(|(_, n)| *n).collect::<Vec<_>>())?;
    m.add("METHODS", Method::ALL.iter().map(|(_, n)| *n).collect::<Vec<_>>())?;
    m.add("SHAPES", PulseShape::NAMES.to_vec())?;
    m.add("MODELS", ModelName::ALL.iter().map(|(_, n)| *n).collect::<Vec<_>>())?;
    let solve = SolveConfig::default();
    let defaults = PyDict::new(m.py());
    defaults.set_item("t_end", solve.t_end)?;
    defaults.set_item("rtol", solve.opts.rtol)?;
    defaults.set_item("atol", solve.opts.atol)?;
    defaults.set_item("max_steps", solve.opts.max_steps)?;
    defaults.set_item("gravity", solve.gravity.name())?;
    defaults.set_item("method", solve.opts.method.name())?;
    m.add("SOLVER_DEFAULTS", defaults)?;
    // Table 1 and MODEL.md's yaw defaults, by field name: the Python classes' defaults.
    let params = PyDict::new(m.py());
    let planar = Params::default().to_array();
    for (name, value) in PARAM_NAMES.iter().zip(planar) {
        params.set_item(*name, value)?;
    }
    let yaw = SpatialParams::default();
    for (name, value) in YAW_PARAM_NAMES.iter().zip([yaw.e, yaw.it, yaw.k3, yaw.c3, yaw.psi0]) {
        params.set_item(*name, value)?;
    }
    m.add("PARAM_DEFAULTS", params)?;
    m.add_class::<CoreBurst>()?;
    m.add_class::<SolverOptions>()?;
    m.add_function(wrap_pyfunction!(simulate_batch, m)?)?;
    m.add_function(wrap_pyfunction!(simulate_one, m)?)?;
    m.add_function(wrap_pyfunction!(validate_params, m)?)?;
    m.add_function(wrap_pyfunction!(param_names, m)?)?;
    m.add_function(wrap_pyfunction!(rhs, m)?)?;
    m.add_function(wrap_pyfunction!(status_messages, m)?)?;
    m.add_function(wrap_pyfunction!(_panic_for_tests, m)?)?;
    Ok(())
}
