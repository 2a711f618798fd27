//! Export out: the result dicts' scalar, load and shot columns.

use super::*;

/// The status text of a solve, with the time it stopped at if it failed.
pub(super) fn status_message(status: Status, t_reached: f64) -> String {
    match status {
        Status::Success => status.message().to_string(),
        other => format!("{} (stopped at t = {t_reached} s)", other.message()),
    }
}

/// Put the result columns of `s` (solves of a model with `dof` coordinates and `n_state`
/// state values) into the dict, as the schema ([`RESULTS`]) names them; the shot
/// columns come from `shots` (rows x `shape` x [`shot_values`], h before v). One solve
/// (`shape` without a row axis, a single summary) gets Python scalars for its scalar
/// columns and one-dimensional arrays for its state and shots: a single call's result
/// is built without an array per number.
pub(super) fn result_dict<'py>(
    py: Python<'py>,
    d: &Bound<'py, PyDict>,
    s: &[Summary],
    (n_state, dof): (usize, usize),
    shots: &[f64],
    shape: &[usize],
) -> PyResult<()> {
    let w = shot_values(dof);
    let one = shape.len() == 1 && s.len() == 1;
    for c in columns(dof) {
        match c.source {
            Source::Real(get) if one => d.set_item(c.name, get(&s[0]))?,
            Source::Real(get) => d.set_item(c.name, s.iter().map(get).collect::<Vec<f64>>().into_pyarray(py))?,
            Source::Count(get) if one => d.set_item(c.name, get(&s[0].stats))?,
            Source::Count(get) => {
                d.set_item(c.name, s.iter().map(|r| get(&r.stats)).collect::<Vec<u64>>().into_pyarray(py))?
            }
            Source::Status if one => d.set_item(c.name, s[0].status as i8)?,
            Source::Status => {
                d.set_item(c.name, s.iter().map(|r| r.status as i8).collect::<Vec<i8>>().into_pyarray(py))?
            }
            Source::State => {
                let y: Vec<f64> = s.iter().flat_map(|r| r.y_end[..n_state].iter().copied()).collect();
                if one {
                    d.set_item(c.name, y.into_pyarray(py))?
                } else {
                    d.set_item(c.name, y.into_pyarray(py).reshape([s.len(), n_state])?)?
                }
            }
            Source::Shot(k) => {
                let at = shot_value_index(dof, k);
                let values: Vec<f64> = shots.iter().skip(at).step_by(w).copied().collect();
                d.set_item(c.name, values.into_pyarray(py).reshape(shape)?)?
            }
        }
    }
    Ok(())
}

/// The result schema for Python: (name, SI unit, meaning, yaw only, kind) per column.
pub(super) fn schema() -> Vec<(&'static str, &'static str, &'static str, bool, &'static str)> {
    RESULTS
        .iter()
        .map(|c| {
            let kind = match c.source {
                Source::Real(_) => "real",
                Source::Count(_) => "count",
                Source::Status => "status",
                Source::State => "state",
                Source::Shot(_) => "shot",
            };
            (c.name, c.unit, c.doc, c.yaw_only, kind)
        })
        .collect()
}

/// Append to `v` without the abort of a failed allocation; false if it failed.
pub(super) fn try_push<T: Copy>(v: &mut Vec<T>, values: &[T]) -> bool {
    v.try_reserve(values.len()).is_ok() && {
        v.extend_from_slice(values);
        true
    }
}
