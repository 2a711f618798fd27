//! The solve entry points and the checks the Python layer calls.

use super::*;

/// Solve a validated batch of model `M` with the GIL released; the result dict.
pub(super) fn batch_dict<'py, M: RowModel<N>, const N: usize>(
    py: Python<'py>,
    input: &BatchInput<'_>,
    threads: Option<usize>,
    row_offset: usize,
) -> PyResult<Bound<'py, PyDict>> {
    // Validate everything (with the GIL released: a million rows take a tenth of a second,
    // in which other Python threads and the signal handlers run), then size the outputs
    // (an impossible size is an error, not an abort), then solve with the GIL released,
    // checking for Ctrl-C meanwhile.
    let valid = py.detach(|| input.validate::<M, N>()).map_err(|e| e.offset_row(row_offset))?;
    let (n, rounds, w) = (valid.rows(), input.burst.rounds, shot_values(M::DOF));
    let n_t = input.t_eval.map_or(0, <[f64]>::len);
    let pool = pool::pool(threads)?;
    let mut summaries = try_filled("the batch summaries", n, Summary::default())?;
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
    result_dict(py, &d, &summaries, (N, M::DOF), &shots, &[n, rounds])?;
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
pub(super) fn simulate_batch<'py>(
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
    let threads = threads_arg(threads)?;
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
    with_model!(model, |M, N| batch_dict::<M, N>(py, &input, threads, row_offset))
}

/// Solve one trajectory of a validated model and keep it: the state at every accepted
/// step (or at `t_eval`), plus the summary outputs.
pub(super) fn one_dict<'py, M: Dynamics<N>, const N: usize>(
    py: Python<'py>,
    model: M,
    burst: &Burst,
    cfg: SolveConfig,
    t_eval: Option<Vec<f64>>,
) -> PyResult<Bound<'py, PyDict>> {
    check_burst_fits(burst, cfg.t_end)?;
    if let Some(t) = &t_eval {
        check_t_eval(t, cfg.t_end)?;
    }
    let (rounds, w) = (burst.rounds, shot_values(M::DOF));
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
    result_dict(py, &d, std::slice::from_ref(&summary), (N, M::DOF), &shots, &[rounds])?;
    let n_t = t.len();
    d.set_item("t", t.into_pyarray(py))?;
    // (n, N) row-major; Python transposes to scipy's (N, n) view.
    d.set_item("y", y.into_pyarray(py).reshape([n_t, N])?)?;
    d.set_item("message", status_message(summary.status, summary.t_reached))?;
    Ok(d)
}

/// Solve one trajectory and keep it (see `shoulderfire.simulate`).
#[pyfunction]
#[pyo3(signature = (params, burst, options, t_eval=None, model="planar"))]
pub(super) fn simulate_one<'py>(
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
    with_model!(model, |M, N| one_dict::<M, N>(py, M::from_row(&row, cfg.gravity)?, &burst.inner, cfg, t_eval))
}

/// Raise InputError if a parameter row of `model` (`param_names(model)` order, SI) is invalid.
#[pyfunction]
#[pyo3(signature = (row, model="planar"))]
pub(super) fn validate_params(row: PyReadonlyArray1<'_, f64>, model: &str) -> PyResult<()> {
    let row = row.as_array().to_vec();
    with_model!(ModelName::parse(model)?, |M, N| <M as RowModel<N>>::check_row(&row))?;
    Ok(())
}

/// dy/dt of `model` with parameter row `row` under the axial gas force `force` (N) and a
/// device's normal forces `normal_v`, `normal_h` (N) and the aim torques `aim_pitch`,
/// `aim_yaw` (N m) at state `y`: the kernel's right-hand side, for checks against independent derivations.
#[pyfunction]
#[pyo3(signature = (row, force, y, gravity="compensated", model="planar", normal_v=0.0, normal_h=0.0, aim_pitch=0.0, aim_yaw=0.0))]
#[allow(clippy::too_many_arguments)]
pub(super) fn rhs<'py>(
    py: Python<'py>,
    row: PyReadonlyArray1<'_, f64>,
    force: f64,
    y: PyReadonlyArray1<'_, f64>,
    gravity: &str,
    model: &str,
    normal_v: f64,
    normal_h: f64,
    aim_pitch: f64,
    aim_yaw: f64,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let (row, y) = (row.as_array().to_vec(), y.as_array().to_vec());
    let gravity = Gravity::from_name(gravity)?;
    crate::error::finite("force", force)?;
    crate::error::finite("normal_v", normal_v)?;
    crate::error::finite("normal_h", normal_h)?;
    crate::error::finite("aim_pitch", aim_pitch)?;
    crate::error::finite("aim_yaw", aim_yaw)?;
    let drive = Drive { gas: Gas { axial: force, normal_v, normal_h }, aim: Aim { pitch: aim_pitch, yaw: aim_yaw } };
    let size_check = |n: usize| match y.len() == n {
        true => Ok(()),
        false => Err(InputError::new_err(format!("`y` needs {n} values, got {}", y.len()))),
    };
    let dy: Vec<f64> = with_model!(ModelName::parse(model)?, |M, N| {
        let m = M::from_row(&row, gravity)?;
        size_check(N)?;
        Dynamics::rhs(&m, drive, &SVector::<f64, N>::from_column_slice(&y)).iter().copied().collect()
    });
    Ok(dy.into_pyarray(py))
}

/// The parameter columns of `model`, in batch-matrix order.
#[pyfunction]
pub(super) fn param_names(model: &str) -> PyResult<Vec<&'static str>> {
    Ok(ModelName::parse(model)?.param_names())
}

/// Every status as (code, name, message), for the Python Status enum.
#[pyfunction]
pub(super) fn status_codes() -> Vec<(u8, &'static str, &'static str)> {
    Status::ALL.iter().map(|(s, name)| (*s as u8, *name, s.message())).collect()
}

/// The end time that follows a burst of `rounds` at `rate_rpm` (s): the default `t_end`.
#[pyfunction]
pub(super) fn t_end_after(rounds: usize, rate_rpm: f64) -> f64 {
    Burst::t_end_after(rounds, rate_rpm)
}

/// The shoulder force K1 (X0 - x) - C1 x_dot (N), elementwise over equal-length arrays:
/// the core's formula, the one the engine's loads use.
#[pyfunction]
pub(super) fn shoulder_force<'py>(
    py: Python<'py>,
    k1: PyReadonlyArray1<'_, f64>,
    c1: PyReadonlyArray1<'_, f64>,
    x0: PyReadonlyArray1<'_, f64>,
    x: PyReadonlyArray1<'_, f64>,
    xdot: PyReadonlyArray1<'_, f64>,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let cols = [k1.as_array(), c1.as_array(), x0.as_array(), x.as_array(), xdot.as_array()];
    let n = cols[0].len();
    if cols.iter().any(|c| c.len() != n) {
        return Err(InputError::new_err("shoulder_force: the five arrays need equal lengths"));
    }
    let mut out = crate::error::try_vec_with_capacity("shoulder forces", n)?;
    out.extend((0..n).map(|i| params::shoulder_force(cols[0][i], cols[1][i], cols[2][i], cols[3][i], cols[4][i])));
    Ok(out.into_pyarray(py))
}
