//! The only module that knows Python: thin PyO3 wrappers over the pure core, split by
//! direction: `convert` (inputs in), `export` (results out), `interrupt` (panics,
//! Ctrl-C and the GIL), `burst` (the burst class), `solve` (the entry points). This
//! file registers them, and holds the imports every part shares.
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

use crate::error::{checked_len, try_filled, CoreError};
use crate::method::rk::{Method, Options, Status};
use crate::models::burst::{Burst, DEFAULT_MUZZLE_VELOCITY};
use crate::models::control::Aim;
use crate::models::device::{Device, Gas};
use crate::models::dynamics::{Drive, Dynamics};
use crate::models::gravity::Gravity;
use crate::models::params::{self, PARAM_NAMES};
use crate::models::planar::{Planar, N_PLANAR};
use crate::models::pulse::{PulseShape, Table};
use crate::models::spatial::{Spatial, SpatialParams, N_SPATIAL, YAW_PARAM_NAMES};
use crate::observe::shots::{shot_value_index, shot_values};
use crate::observe::summary::{columns, Source, Summary, RESULTS};
use crate::solve::batch::{check_t_eval, run_batch_until, BatchInput, BatchOutput, RowModel, N_BURST_COLS};
use crate::solve::config::SolveConfig;
use crate::solve::pool;
use crate::solve::simulate::{check_burst_fits, solve_into_polled};

// The exceptions are Python classes (shoulderfire/util/errors.py), so that they pickle
// and can subclass TypeError and MemoryError too.
pyo3::import_exception!(shoulderfire.util.errors, InputError);
pyo3::import_exception!(shoulderfire.util.errors, InputTooLargeError);

mod burst;
mod convert;
mod cycle;
mod export;
mod hits;
mod interior;
mod interrupt;
mod solve;

use burst::*;
use convert::*;
use export::*;
use interrupt::*;
use solve::*;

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
    m.add("FLIGHT_TERMS", crate::impact::flight::TERMS.to_vec())?;
    m.add("NEGLIGIBLE_PAIR_WEIGHT", crate::impact::hits::NEGLIGIBLE_WEIGHT)?;
    let solve = SolveConfig::default();
    let defaults = PyDict::new(m.py());
    // No t_end: the Python layer's default follows the burst (simulation.default_t_end).
    defaults.set_item("rtol", solve.opts.rtol)?;
    defaults.set_item("atol", solve.opts.atol)?;
    defaults.set_item("max_steps", solve.opts.max_steps)?;
    defaults.set_item("gravity", solve.gravity.name())?;
    defaults.set_item("method", solve.opts.method.name())?;
    m.add("SOLVER_DEFAULTS", defaults)?;
    // Table 1 and MODEL.md's yaw defaults, by field name: the Python classes' defaults.
    let params = PyDict::new(m.py());
    let spatial = SpatialParams::default().to_row();
    for (name, value) in PARAM_NAMES.iter().chain(YAW_PARAM_NAMES.iter()).zip(spatial) {
        params.set_item(*name, value)?;
    }
    m.add("PARAM_DEFAULTS", params)?;
    // The default burst (MODEL.md's shots, a bare muzzle), by field name.
    let b = Burst::default();
    let burst = PyDict::new(m.py());
    burst.set_item("rounds", b.rounds)?;
    for (name, value) in [
        ("rate_rpm", b.rate_rpm),
        ("impulse", b.impulse),
        ("duration", b.duration),
        ("barrel_time", b.barrel_time),
        ("muzzle_velocity", b.muzzle_velocity),
        ("eta", b.device.eta),
        ("kappa_v", b.device.kappa_v),
        ("kappa_h", b.device.kappa_h),
    ] {
        burst.set_item(name, value)?;
    }
    burst.set_item("shape", b.shape.name())?;
    m.add("BURST_DEFAULTS", burst)?;
    // The result schema: every output's name, unit and meaning.
    m.add("RESULTS", schema())?;
    m.add_class::<CoreBurst>()?;
    m.add_class::<SolverOptions>()?;
    m.add_function(wrap_pyfunction!(simulate_batch, m)?)?;
    m.add_function(wrap_pyfunction!(simulate_one, m)?)?;
    m.add_function(wrap_pyfunction!(validate_params, m)?)?;
    m.add_function(wrap_pyfunction!(param_names, m)?)?;
    m.add_function(wrap_pyfunction!(rhs, m)?)?;
    m.add_function(wrap_pyfunction!(hits::flight_impacts, m)?)?;
    m.add_function(wrap_pyfunction!(hits::hit_distribution, m)?)?;
    m.add_function(wrap_pyfunction!(hits::shot_probabilities, m)?)?;
    m.add_function(wrap_pyfunction!(hits::group_columns, m)?)?;
    m.add_function(wrap_pyfunction!(status_codes, m)?)?;
    m.add_function(wrap_pyfunction!(t_end_after, m)?)?;
    m.add_function(wrap_pyfunction!(shoulder_force, m)?)?;
    cycle::register(m)?;
    interior::register(m)?;
    #[cfg(feature = "test-hooks")]
    m.add_function(wrap_pyfunction!(_panic_for_tests, m)?)?;
    #[cfg(feature = "test-hooks")]
    m.add_function(wrap_pyfunction!(interrupt::_scalar_cycle_solves, m)?)?;
    #[cfg(feature = "test-hooks")]
    m.add_function(wrap_pyfunction!(interrupt::_scalar_integrators, m)?)?;
    Ok(())
}
