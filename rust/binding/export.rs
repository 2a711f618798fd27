//! Export out: the result dicts' scalar, load and shot columns.

use super::*;

/// A named scalar output of a report and how to read it.
type Scalar<S> = (&'static str, fn(&S) -> f64);

/// What the binding reads of a model's per-solve report.
pub(super) trait Report: Copy + Send + 'static {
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
pub(super) const LOAD_NAMES: [&str; 3] = ["peak_shoulder_force", "shoulder_force_time", "shoulder_impulse"];
/// The dissipated energy of damper C1, C2, C3.
pub(super) const DAMPER_NAMES: [&str; 3] = ["dissipated_recoil", "dissipated_pitch", "dissipated_yaw"];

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
pub(super) fn status_message(status: Status, t_reached: f64) -> String {
    match status {
        Status::Success => status.message().to_string(),
        other => format!("{} (stopped at t = {t_reached} s)", other.message()),
    }
}

pub(super) fn summary_dict<'py, S: Report>(
    py: Python<'py>,
    d: &Bound<'py, PyDict>,
    s: &[S],
    n_state: usize,
) -> PyResult<()> {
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
pub(super) fn shots_dict<'py>(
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

/// Append to `v` without the abort of a failed allocation; false if it failed.
pub(super) fn try_push<T: Copy>(v: &mut Vec<T>, values: &[T]) -> bool {
    v.try_reserve(values.len()).is_ok() && {
        v.extend_from_slice(values);
        true
    }
}
