//! shoulderfire: the man-gun model of shoulder-supported automatic fire.
//!
//! A pure Rust core (model, excitation, integrator, batch); the Python binding
//! lives in [`python`] behind the `python` cargo feature.

// Lane loops index several arrays by the same lane: an index reads clearer than zips.
#![allow(clippy::needless_range_loop)]
// `!(x <= limit)` is meant: it is true for NaN too.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

pub mod batch;
pub mod error;
pub mod excitation;
pub mod fastmath;
pub mod lanes;
pub mod loads;
pub mod model;
pub mod params;
pub mod pool;
pub mod rk;
pub mod simd;
pub mod simulate;
pub mod solution;
pub mod spatial;
pub mod system;
pub mod tableau;

#[cfg(feature = "python")]
mod python;

pub use error::CoreError;
pub use excitation::{Burst, PulseShape, Table};
pub use model::Summary;
pub use model::{Gravity, ManGun, State};
pub use params::Params;
pub use rk::{Options, Stats, Status};
pub use simulate::solve;
pub use solution::SolveConfig;
