//! Panics and Ctrl-C: a Rust panic becomes a Python RuntimeError, a solve waits
//! with the GIL released and sees Ctrl-C within SIGNAL_POLL, and the core's errors
//! map to the package's exceptions.

use super::*;

/// How often a waiting solve checks for Ctrl-C.
pub(super) const SIGNAL_POLL: Duration = Duration::from_millis(20);

/// Run `f`, turning a Rust panic (a bug) into a Python RuntimeError instead of
/// pyo3's PanicException, which `except Exception` would not catch.
pub(super) fn guard_panics<T>(f: impl FnOnce() -> T) -> PyResult<T> {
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
pub(super) fn run_interruptible<T: Send>(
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

/// For the test suite only (the `test-hooks` feature): how many cycling trajectories the
/// scalar reference integrator has solved in this process (production runs on lanes: 0).
#[cfg(feature = "test-hooks")]
#[pyfunction]
pub(super) fn _scalar_cycle_solves() -> u64 {
    crate::solve::cycle::scalar_cycle_solves()
}

/// For the test suite only (the `test-hooks` feature): how many scalar integrators
/// (`rk::Solver`, the references' attempt loop) this process has made (production solves,
/// fixed-rate and cycling, run on the lane engine's step control: 0).
#[cfg(feature = "test-hooks")]
#[pyfunction]
pub(super) fn _scalar_integrators() -> u64 {
    crate::method::rk::scalar_integrators()
}

/// For the test suite only (the `test-hooks` feature): panic inside the core, directly or
/// inside a rayon batch, to check that a panic surfaces as a Python RuntimeError.
#[cfg(feature = "test-hooks")]
#[pyfunction]
pub(super) fn _panic_for_tests(py: Python<'_>, in_parallel: bool) -> PyResult<()> {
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

/// A core error as the package's exception, with its `field` and `row` as attributes
/// (structured, so that no caller has to find them again in the message).
impl From<CoreError> for PyErr {
    fn from(e: CoreError) -> PyErr {
        let message = e.to_string();
        let err = match &e {
            CoreError::TooLarge(_) => InputTooLargeError::new_err(message),
            _ => InputError::new_err(message),
        };
        Python::attach(|py| {
            let value = err.value(py);
            // Setting an attribute on a fresh exception instance cannot fail short of
            // memory exhaustion; the message alone is still right then.
            let _ = value.setattr("field", e.field());
            let _ = value.setattr("row", e.row());
        });
        err
    }
}
