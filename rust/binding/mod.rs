//! The Python binding (the `python` feature): the only code that knows Python.

mod python;
