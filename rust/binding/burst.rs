//! The burst class: a validated `Burst`, built once per Python `Burst`.

use super::*;

/// A validated burst, built once per Python `Burst` and shared by every call.
#[pyclass(frozen, module = "shoulderfire._core")]
#[derive(Clone)]
pub struct CoreBurst {
    pub(super) inner: Burst,
}

pub(super) fn shape_from_name(
    shape: &str,
    table_t: Option<PyReadonlyArray1<'_, f64>>,
    table_f: Option<PyReadonlyArray1<'_, f64>>,
) -> PyResult<PulseShape> {
    // The table is read only for the tabulated shape (the one that carries it).
    let table = match (table_t, table_f) {
        (Some(t), Some(f)) if shape == PulseShape::NAMES[4] => {
            Some(Table::new(&t.as_array().to_vec(), &f.as_array().to_vec())?.0)
        }
        _ => None,
    };
    Ok(PulseShape::from_name(shape, table)?)
}

#[pymethods]
impl CoreBurst {
    #[new]
    #[pyo3(signature = (shape, rounds, impulse, duration, rate_rpm, barrel_time, table_t=None, table_f=None, *,
                        muzzle_velocity=None, eta=0.0, kappa_v=0.0, kappa_h=0.0, bore_impulse=None))]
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
        muzzle_velocity: Option<f64>,
        eta: f64,
        kappa_v: f64,
        kappa_h: f64,
        bore_impulse: Option<f64>,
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
            muzzle_velocity: muzzle_velocity.unwrap_or(DEFAULT_MUZZLE_VELOCITY),
            device: Device { eta, kappa_v, kappa_h },
            bore_impulse,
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

    /// Time between shot starts, 60 / rate_rpm (s).
    #[getter]
    fn period(&self) -> f64 {
        self.inner.period()
    }

    /// Each shot's start (s), and with `exit` its muzzle exit: the core's burst timing.
    #[pyo3(signature = (exit=false))]
    fn shot_times<'py>(&self, py: Python<'py>, exit: bool) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let b = &self.inner;
        let mut out = crate::error::try_vec_with_capacity("shot times", b.rounds)?;
        out.extend((0..b.rounds).map(|k| if exit { b.muzzle_exit(k) } else { b.shot_time(k) }));
        Ok(out.into_pyarray(py))
    }
}
