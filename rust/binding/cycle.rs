//! The operating group's entry points: a batch of cycling trajectories, and its
//! right-hand side for checks against independent derivations.

use super::*;
use crate::models::carrier::Firing;
use crate::models::carrier::{free_accel, Carrier, FireMode, Host, CARRIER_NAMES, N_CARRIER};
use crate::observe::cycle::{CycleReport, Outcome};
use crate::solve::cycle_batch::{run_cycles, CycleBatch, CycleBatchOut};

fn cycle_dict<'py, M: RowModel<N> + Host<N>, const N: usize, const NF: usize>(
    py: Python<'py>,
    batch: &CycleBatch<'_>,
    threads: Option<usize>,
    row_offset: usize,
) -> PyResult<Bound<'py, PyDict>> {
    let rows = py.detach(|| batch.validate::<M, N>()).map_err(|e| e.offset_row(row_offset))?;
    let (n, rounds, w, n_t) = (rows.len(), batch.burst.rounds, shot_values(M::DOF), batch.t_eval.len());
    let pool = pool::pool(threads)?;
    let mut summaries = try_filled("the batch summaries", n, Summary::default())?;
    let mut reports = try_filled("the cycle reports", n, CycleReport::failed())?;
    let mut shots = try_filled("`shot_angles` (rows x rounds)", checked_len("`shot_angles`", &[n, rounds, w])?, 0.0)?;
    let mut samples = try_filled("`samples`", checked_len("`samples`", &[n, n_t, NF])?, 0.0)?;
    let done = run_interruptible(py, &pool, |stop| {
        let out = CycleBatchOut {
            summaries: &mut summaries,
            reports: &mut reports,
            shot_angles: &mut shots,
            samples: (n_t > 0).then_some(&mut samples[..]),
        };
        pool.install(|| run_cycles::<M, N, NF>(batch, &rows, out, stop))
    })?;
    if !done {
        return Err(PyRuntimeError::new_err("internal error: the batch stopped without a signal"));
    }
    if NF > N + 2 && n_t > 0 {
        // The state holds the chamber's pressure scaled (`PortDrive::state_scale`): back to Pa.
        for (row, chunk) in rows.iter().zip(samples.chunks_mut(n_t * NF)) {
            let scale = row.port.map_or(1.0, |p| p.state_scale(row.carrier.m_c));
            for k in 0..n_t {
                chunk[k * NF + N + 2] /= scale;
            }
        }
    }
    let d = PyDict::new(py);
    result_dict(py, &d, &summaries, (N, M::DOF), &shots, &[n, rounds])?;
    let padded = |get: &dyn Fn(&CycleReport) -> &[f64]| -> Vec<f64> {
        reports
            .iter()
            .flat_map(|r| {
                let v = get(r);
                (0..rounds).map(move |k| v.get(k).copied().unwrap_or(f64::NAN))
            })
            .collect()
    };
    d.set_item("shot_times", padded(&|r| &r.shot_times).into_pyarray(py).reshape([n, rounds])?)?;
    d.set_item("travel", padded(&|r| &r.travel).into_pyarray(py).reshape([n, rounds])?)?;
    let col = |get: fn(&CycleReport) -> f64| reports.iter().map(get).collect::<Vec<f64>>();
    d.set_item(
        "rounds_fired",
        reports.iter().map(|r| r.shot_times.len() as u64).collect::<Vec<u64>>().into_pyarray(py),
    )?;
    d.set_item("outcome", reports.iter().map(|r| r.outcome.code() as i8).collect::<Vec<i8>>().into_pyarray(py))?;
    d.set_item("cyclic_rate", col(CycleReport::cyclic_rate).into_pyarray(py))?;
    d.set_item("carrier_peak_velocity", col(|r| r.carrier_peak_velocity).into_pyarray(py))?;
    d.set_item("peak_buffer_force", col(|r| r.peak_buffer_force).into_pyarray(py))?;
    d.set_item("s_end", col(|r| r.s_end).into_pyarray(py))?;
    d.set_item("sd_end", col(|r| r.sd_end).into_pyarray(py))?;
    if n_t > 0 {
        d.set_item("samples", samples.into_pyarray(py).reshape([n, n_t, NF])?)?;
    }
    Ok(d)
}

/// Solve cycling trajectories (see `shoulderfire.simulate_cycle`): `params` (n, P) model
/// rows, `carrier` (n, 12) operating-group rows, the fire `mode` ("automatic" or "semi")
/// and for semi the trigger `pulls` (s). `early_end`: end each row once its burst is decided
/// (the default end of one solve); false honours the options' t_end for every row.
/// `port` (n, 16): the port drive's rows (none: the carrier's impulse drive; with it the
/// samples carry the chamber's p_k last); `loads` (n, 9): loads along the path and the
/// bolt's pick-up; `pad` (n, 3): the shoulder as a one-sided pad with a grip.
#[pyfunction]
#[pyo3(signature = (params, carrier, burst, burst_rows, options, mode, pulls=None, t_eval=None, threads=None, row_offset=0, model="planar", early_end=false, port=None, loads=None, pad=None))]
#[allow(clippy::too_many_arguments)]
pub(super) fn simulate_cycle<'py>(
    py: Python<'py>,
    params: PyReadonlyArray2<'py, f64>,
    carrier: PyReadonlyArray2<'py, f64>,
    burst: &CoreBurst,
    burst_rows: Option<PyReadonlyArray2<'py, f64>>,
    options: &SolverOptions,
    mode: &str,
    pulls: Option<PyReadonlyArray1<'py, f64>>,
    t_eval: Option<PyReadonlyArray1<'py, f64>>,
    threads: Option<i64>,
    row_offset: usize,
    model: &str,
    early_end: bool,
    port: Option<PyReadonlyArray2<'py, f64>>,
    loads: Option<PyReadonlyArray2<'py, f64>>,
    pad: Option<PyReadonlyArray2<'py, f64>>,
) -> PyResult<Bound<'py, PyDict>> {
    let model = ModelName::parse(model)?;
    let mode = FireMode::from_name(mode)?;
    if mode == FireMode::Fixed {
        return Err(InputError::new_err(
            "mode \"fixed\" has no cycle: solve it with simulate_batch (the carrier stays locked)",
        ));
    }
    let threads = threads_arg(threads)?;
    let (ps, cs) = (params.shape(), carrier.shape());
    if cs[1] != N_CARRIER || cs[0] != ps[0] {
        return Err(InputError::new_err(format!(
            "`carrier` needs shape ({}, {N_CARRIER}) ({}), got {:?}",
            ps[0],
            CARRIER_NAMES.join(", "),
            cs
        )));
    }
    let names = model.param_names();
    if ps[1] != names.len() {
        return Err(InputError::new_err(format!(
            "`params` needs {} columns ({}), got shape {:?}",
            names.len(),
            names.join(", "),
            ps
        )));
    }
    let (p_rows, c_rows) = (contiguous(&params), contiguous(&carrier));
    let b_rows = match &burst_rows {
        None => None,
        Some(b) if b.shape() == [ps[0], N_BURST_COLS] => Some(contiguous(b)),
        Some(b) => {
            return Err(InputError::new_err(format!(
                "`burst_rows` needs shape ({}, {N_BURST_COLS}), got {:?}",
                ps[0],
                b.shape()
            )))
        }
    };
    let shaped = |a: &Option<PyReadonlyArray2<'py, f64>>, what: &str, w: usize| -> PyResult<Option<Vec<f64>>> {
        match a {
            None => Ok(None),
            Some(r) if r.shape() == [ps[0], w] => Ok(Some(contiguous(r))),
            Some(r) => Err(InputError::new_err(format!("`{what}` needs shape ({}, {w}), got {:?}", ps[0], r.shape()))),
        }
    };
    let port_rows = shaped(&port, "port", crate::models::gas_port::N_PORT)?;
    let load_rows = shaped(&loads, "loads", crate::models::path_loads::N_LOADS)?;
    let pad_rows = shaped(&pad, "pad", crate::models::shoulder_pad::N_PAD)?;
    let firing = Firing { mode, pulls: pulls.map(|p| p.as_array().to_vec()).unwrap_or_default(), early_end };
    let t_eval = t_eval.map(|t| t.as_array().to_vec()).unwrap_or_default();
    let batch = CycleBatch {
        params: &p_rows,
        carriers: &c_rows,
        ports: port_rows.as_deref(),
        loads: load_rows.as_deref(),
        pads: pad_rows.as_deref(),
        burst: &burst.inner,
        burst_rows: b_rows.as_deref(),
        firing: &firing,
        cfg: options.cfg,
        t_eval: &t_eval,
    };
    if batch.ports.is_some() {
        with_model!(model, |M, N| cycle_dict::<M, N, { N + 3 }>(py, &batch, threads, row_offset))
    } else {
        with_model!(model, |M, N| cycle_dict::<M, N, { N + 2 }>(py, &batch, threads, row_offset))
    }
}

/// dy/dt with the carrier free (out of battery) of `model` with parameter row `row` and
/// carrier row `carrier`, at the full state `y` (the model's, then s and s_dot), under the
/// axial gas force `force`, the carrier drive `f_c` and the buffer force `f_b` (N).
#[pyfunction]
#[pyo3(signature = (row, carrier, y, force=0.0, f_c=0.0, f_b=0.0, gravity="compensated", model="planar"))]
#[allow(clippy::too_many_arguments)]
pub(super) fn carrier_rhs<'py>(
    py: Python<'py>,
    row: PyReadonlyArray1<'_, f64>,
    carrier: PyReadonlyArray1<'_, f64>,
    y: PyReadonlyArray1<'_, f64>,
    force: f64,
    f_c: f64,
    f_b: f64,
    gravity: &str,
    model: &str,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let (row, y) = (row.as_array().to_vec(), y.as_array().to_vec());
    let c = Carrier::from_slice(&carrier.as_array().to_vec())?;
    let gravity = Gravity::from_name(gravity)?;
    let dy: Vec<f64> = with_model!(ModelName::parse(model)?, |M, N| {
        let m = M::from_row(&row, gravity)?;
        if y.len() != N + 2 {
            return Err(InputError::new_err(format!("`y` needs {} values, got {}", N + 2, y.len())));
        }
        let yb = SVector::<f64, N>::from_column_slice(&y[..N]);
        let (qdd, sdd) = free_accel(&m, &c, Gas::axial(force).into(), &yb, y[N], y[N + 1], f_c, f_b, 0.0);
        let d = M::DOF;
        let mut out: Vec<f64> = y[d..2 * d].to_vec();
        out.extend_from_slice(&qdd[..d]);
        out.push(y[N + 1]);
        out.push(sdd);
        out
    });
    Ok(dy.into_pyarray(py))
}

/// The fire modes, outcomes, carrier fields and their defaults, for the Python layer.
pub(super) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("FIRE_MODES", FireMode::ALL.iter().map(|(_, n)| *n).collect::<Vec<_>>())?;
    m.add("OUTCOMES", Outcome::ALL.iter().map(|(_, n)| *n).collect::<Vec<_>>())?;
    m.add("CARRIER_NAMES", CARRIER_NAMES.to_vec())?;
    let defaults = PyDict::new(m.py());
    for (name, value) in CARRIER_NAMES.iter().zip(Carrier::default().to_array()) {
        defaults.set_item(*name, value)?;
    }
    m.add("CARRIER_DEFAULTS", defaults)?;
    m.add_function(wrap_pyfunction!(simulate_cycle, m)?)?;
    m.add_function(wrap_pyfunction!(carrier_rhs, m)?)?;
    Ok(())
}
