//! Conversion in: the solver options, the model names, numpy inputs.

use super::*;

/// The options of a solve, given once by keyword and validated (`shoulderfire.solve.simulation`
/// builds one per call): both solve functions take this object, not six positional values.
#[pyclass(frozen, module = "shoulderfire._core")]
pub struct SolverOptions {
    pub(super) cfg: SolveConfig,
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

pub(super) fn config(
    t_end: f64,
    rtol: f64,
    atol: f64,
    max_steps: i64,
    gravity: &str,
    method: &str,
) -> PyResult<SolveConfig> {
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

/// The `threads` argument of a batch: None for the default, else a count >= 1.
pub(super) fn threads_arg(threads: Option<i64>) -> PyResult<Option<usize>> {
    match threads {
        None => Ok(None),
        Some(k) if k >= 1 => Ok(Some(k as usize)),
        Some(k) => Err(CoreError::value("threads", k as f64, ">= 1").into()),
    }
}

/// A contiguous copy only when numpy hands a strided view.
pub(super) fn contiguous(a: &PyReadonlyArray2<'_, f64>) -> Vec<f64> {
    a.as_array().iter().copied().collect()
}

/// The models the binding solves, by their Python names.
#[derive(Clone, Copy, PartialEq, Eq)]
pub(super) enum ModelName {
    Planar,
    Spatial,
}

/// `$body` with `$M` the model's type and `$N` its state size: the one `match` on the
/// model, which every entry point goes through.
macro_rules! with_model {
    ($name:expr, |$M:ident, $N:ident| $body:expr) => {
        match $name {
            ModelName::Planar => {
                #[allow(dead_code)]
                type $M = Planar;
                #[allow(dead_code)]
                const $N: usize = N_PLANAR;
                $body
            }
            ModelName::Spatial => {
                #[allow(dead_code)]
                type $M = Spatial;
                #[allow(dead_code)]
                const $N: usize = N_SPATIAL;
                $body
            }
        }
    };
}
pub(super) use with_model;

impl ModelName {
    /// Every model and its name, the one list (exported as `MODELS`).
    pub(super) const ALL: [(ModelName, &'static str); 2] =
        [(ModelName::Planar, "planar"), (ModelName::Spatial, "spatial")];

    pub(super) fn parse(name: &str) -> PyResult<Self> {
        Ok(crate::error::choose("model", name, &Self::ALL)?)
    }

    pub(super) fn param_names(self) -> Vec<&'static str> {
        with_model!(self, |M, N| <M as RowModel<N>>::param_names())
    }
}
