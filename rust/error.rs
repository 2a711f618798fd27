//! The one error type of the core. Solver failures are *not* errors: they are
//! reported per trajectory by [`crate::dopri5::Status`]. Errors are bad inputs.

use std::fmt;

#[derive(Debug, Clone, PartialEq)]
pub enum CoreError {
    /// A scalar input outside its domain: `name` is the user-facing field name.
    InvalidValue { name: &'static str, value: f64, reason: &'static str },
    /// An input array or table that is malformed (shape, ordering, length).
    InvalidInput(String),
    /// Something wrong in one row of a batch; `row` is the 0-based row index.
    InRow { row: usize, source: Box<CoreError> },
}

impl CoreError {
    pub fn value(name: &'static str, value: f64, reason: &'static str) -> Self {
        CoreError::InvalidValue { name, value, reason }
    }

    /// Attach the batch row index to an error.
    pub fn in_row(self, row: usize) -> Self {
        CoreError::InRow { row, source: Box::new(self) }
    }
}

impl fmt::Display for CoreError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            CoreError::InvalidValue { name, value, reason } => {
                write!(f, "`{name}` must be {reason}, got {value:?}")
            }
            CoreError::InvalidInput(msg) => f.write_str(msg),
            CoreError::InRow { row, source } => write!(f, "row {row}: {source}"),
        }
    }
}

impl std::error::Error for CoreError {}

/// Check that `value` is finite; the common first test of every input.
pub fn finite(name: &'static str, value: f64) -> Result<f64, CoreError> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(CoreError::value(name, value, "finite"))
    }
}

pub fn positive(name: &'static str, value: f64) -> Result<f64, CoreError> {
    finite(name, value)?;
    if value > 0.0 {
        Ok(value)
    } else {
        Err(CoreError::value(name, value, "finite and > 0"))
    }
}

pub fn non_negative(name: &'static str, value: f64) -> Result<f64, CoreError> {
    finite(name, value)?;
    if value >= 0.0 {
        Ok(value)
    } else {
        Err(CoreError::value(name, value, "finite and >= 0"))
    }
}
