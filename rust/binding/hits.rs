//! The range card's hot loops: the shots' mean impact points through the flight's
//! small-deviation form, P(k hits) per burst over the shared shift, single shots' P(hit)
//! on a target of rectangles, and the bursts' group statistics.

use numpy::{PyArray1, PyArray2, PyArray3, PyReadonlyArray1, PyReadonlyArray2, PyReadonlyArray3};

use super::*;
use crate::impact::flight::{impacts, Departures, FlightForm, Layout, TERMS};
use crate::impact::group::{group_columns as columns_of, GROUP_COLUMNS};
use crate::impact::hits::{HitProblem, NEGLIGIBLE_WEIGHT};
use crate::impact::shots::shot_probabilities as shots_on_rects;

fn contiguous<'a, D: numpy::ndarray::Dimension>(
    name: &str,
    a: &'a numpy::PyReadonlyArray<'_, f64, D>,
) -> PyResult<&'a [f64]> {
    a.as_slice().map_err(|_| InputError::new_err(format!("`{name}` must be a C-contiguous float64 array")))
}

/// P(exactly c hits), c = 0..=rounds, per burst: `means` (rows, rounds, 2) m, `shot_sd`
/// (rows, 2) m, the shift rule per axis `nodes_*`, `weights_*` (rows, n) and the target's
/// `rects` (parts, 4) m; node pairs lighter than `min_pair_weight` skipped (their summed
/// weight bounds the change); GIL released, rows in parallel.
#[pyfunction]
#[pyo3(signature = (means, shot_sd, nodes_h, weights_h, nodes_v, weights_v, rects, min_pair_weight=NEGLIGIBLE_WEIGHT, threads=None))]
#[allow(clippy::too_many_arguments)]
pub(super) fn hit_distribution<'py>(
    py: Python<'py>,
    means: PyReadonlyArray3<'py, f64>,
    shot_sd: PyReadonlyArray2<'py, f64>,
    nodes_h: PyReadonlyArray2<'py, f64>,
    weights_h: PyReadonlyArray2<'py, f64>,
    nodes_v: PyReadonlyArray2<'py, f64>,
    weights_v: PyReadonlyArray2<'py, f64>,
    rects: PyReadonlyArray2<'py, f64>,
    min_pair_weight: f64,
    threads: Option<usize>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let shape = means.shape().to_vec();
    let (rows, rounds) = (shape[0], shape[1]);
    let problem = HitProblem {
        means: contiguous("means", &means)?,
        shot_sd: contiguous("shot_sd", &shot_sd)?,
        nodes_h: contiguous("nodes_h", &nodes_h)?,
        weights_h: contiguous("weights_h", &weights_h)?,
        nodes_v: contiguous("nodes_v", &nodes_v)?,
        weights_v: contiguous("weights_v", &weights_v)?,
        rects: contiguous("rects", &rects)?,
        min_pair_weight,
        rows,
        rounds,
    };
    let pool = pool::pool(threads)?;
    let mut out = try_filled(
        "the hit distribution (rows x (rounds + 1))",
        checked_len("the hit distribution", &[rows, rounds + 1])?,
        0.0,
    )?;
    py.detach(|| pool.install(|| problem.distribution(&mut out)))?;
    out.into_pyarray(py).reshape([rows, rounds + 1])
}

/// P(hit) of each shot on a target of rectangles: `points` (n, 2) m (h, v), `sd` (n, 2) m
/// (>= 0), `rects` (parts, 4) m; NaN for a non-finite point; GIL released, in parallel.
#[pyfunction]
#[pyo3(signature = (points, sd, rects, threads=None))]
pub(super) fn shot_probabilities<'py>(
    py: Python<'py>,
    points: PyReadonlyArray2<'py, f64>,
    sd: PyReadonlyArray2<'py, f64>,
    rects: PyReadonlyArray2<'py, f64>,
    threads: Option<usize>,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let n = points.shape()[0];
    let (p, s, r) = (contiguous("points", &points)?, contiguous("sd", &sd)?, contiguous("rects", &rects)?);
    let pool = pool::pool(threads)?;
    let mut out = try_filled("the shot probabilities", n, 0.0)?;
    py.detach(|| pool.install(|| shots_on_rects(p, s, r, &mut out)))?;
    Ok(out.into_pyarray(py))
}

/// Group statistics per burst over its rounds fired (NaN points: not fired): `points`
/// (bursts, rounds, 2) m; returns (bursts, 4): MPI h, MPI v, mean radius, extreme spread
/// (m); GIL released, in parallel.
#[pyfunction]
#[pyo3(signature = (points, threads=None))]
pub(super) fn group_columns<'py>(
    py: Python<'py>,
    points: PyReadonlyArray3<'py, f64>,
    threads: Option<usize>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let shape = points.shape().to_vec();
    if shape[2] != 2 {
        return Err(InputError::new_err(format!("impact points need shape (N, rounds, 2), got {shape:?}")));
    }
    let p = contiguous("points", &points)?;
    let pool = pool::pool(threads)?;
    let len = checked_len("the group statistics", &[shape[0], GROUP_COLUMNS])?;
    let mut out = try_filled("the group statistics (bursts x 4)", len, 0.0)?;
    py.detach(|| pool.install(|| columns_of(p, shape[1], &mut out)))?;
    out.into_pyarray(py).reshape([shape[0], GROUP_COLUMNS])
}

/// Mean impact points through the flight's small-deviation form: `terms`, the table's
/// [`TERMS`] in that order, each (tables, ranges); the shots' launch angles `v_angles`,
/// `h_angles` (shots,) rad and deviations `dv0`, `dwind` (shots,) m/s or None (zero), a
/// table serving each equal run of consecutive shots. Returns (ranges, shots, 2) when
/// `range_major`, else (shots, ranges, 2): (h, v) m, from the nominal shot's point when
/// `from_nominal`; GIL released, in parallel.
#[pyfunction]
#[pyo3(signature = (terms, v_angles, h_angles, dv0=None, dwind=None, range_major=false, from_nominal=false, threads=None))]
#[allow(clippy::too_many_arguments)]
pub(super) fn flight_impacts<'py>(
    py: Python<'py>,
    terms: Vec<PyReadonlyArray2<'py, f64>>,
    v_angles: PyReadonlyArray1<'py, f64>,
    h_angles: PyReadonlyArray1<'py, f64>,
    dv0: Option<PyReadonlyArray1<'py, f64>>,
    dwind: Option<PyReadonlyArray1<'py, f64>>,
    range_major: bool,
    from_nominal: bool,
    threads: Option<usize>,
) -> PyResult<Bound<'py, PyArray3<f64>>> {
    if terms.len() != TERMS.len() {
        return Err(InputError::new_err(format!(
            "`terms` needs the {} terms {TERMS:?}, got {}",
            TERMS.len(),
            terms.len()
        )));
    }
    let shape = terms[0].shape().to_vec();
    if let Some(t) = terms.iter().position(|t| t.shape() != shape.as_slice()) {
        return Err(InputError::new_err(format!(
            "term {:?} has shape {:?}, the first {shape:?}",
            TERMS[t],
            terms[t].shape()
        )));
    }
    let slices = terms.iter().zip(TERMS).map(|(t, name)| contiguous(name, t)).collect::<PyResult<Vec<_>>>()?;
    let form = FlightForm { terms: std::array::from_fn(|t| slices[t]), tables: shape[0], ranges: shape[1] };
    let shots = Departures {
        v_angles: contiguous("v_angles", &v_angles)?,
        h_angles: contiguous("h_angles", &h_angles)?,
        dv0: dv0.as_ref().map(|a| contiguous("dv0", a)).transpose()?,
        dwind: dwind.as_ref().map(|a| contiguous("dwind", a)).transpose()?,
    };
    let n = shots.v_angles.len();
    let pool = pool::pool(threads)?;
    let mut out = try_filled(
        "the impact points (shots x ranges x 2)",
        checked_len("the impact points", &[n, form.ranges, 2])?,
        0.0,
    )?;
    py.detach(|| pool.install(|| impacts(&form, &shots, Layout { range_major, from_nominal }, &mut out)))?;
    let dims = if range_major { [form.ranges, n, 2] } else { [n, form.ranges, 2] };
    out.into_pyarray(py).reshape(dims)
}
