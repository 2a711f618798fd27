//! shoulderfire: the man-gun model of shoulder-supported automatic fire.
//!
//! A pure Rust core (model, excitation, integrator, batch); the Python binding
//! lives in [`python`] behind the `python` cargo feature.

pub mod batch;
pub mod dopri5;
pub mod error;
pub mod excitation;
pub mod fastmath;
pub mod lanes;
pub mod model;
pub mod params;
pub mod simd;
pub mod simulate;

#[cfg(feature = "python")]
mod python;

pub use dopri5::{Options, Stats, Status};
pub use error::CoreError;
pub use excitation::{Burst, PulseShape, Table};
pub use model::{Gravity, ManGun, State};
pub use params::Params;
pub use simulate::{solve, SolveConfig, Summary};
