//! shoulderfire: the man-gun model of shoulder-supported automatic fire.
//!
//! A pure Rust core in five layers, each a folder, each using only those below it:
//! [`method`] (the integrator, no physics), [`models`] (the physics: pure dynamics),
//! [`observe`] (what a solve records, written once for every model, and the result
//! schema), [`impact`] (hit statistics at the target) and [`solve`] (the front ends:
//! one trajectory, lanes, batches). The Python binding (`binding/`) sits on
//! top, behind the `python` cargo feature. `error` is shared by all. A module has one
//! path, through its layer (`crate::method::rk`, `crate::models::planar`); only the main
//! types are re-exported at the root. tests/project/test_layers.py checks that no module
//! uses a layer above its own.

// Lane loops index several arrays by the same lane: an index reads clearer than zips.
#![allow(clippy::needless_range_loop)]
// `!(x <= limit)` is meant: it is true for NaN too.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

pub mod error;
pub mod impact;
pub mod method;
pub mod models;
pub mod observe;
pub mod solve;

#[cfg(feature = "python")]
mod binding;

// The types a caller of the core needs, at the root; the modules keep their one path,
// `crate::layer::module` (`crate::method::rk`, `crate::models::planar`, ...).
pub use error::CoreError;
pub use method::rk::{Options, Stats, Status};
pub use models::burst::Burst;
pub use models::gravity::Gravity;
pub use models::params::Params;
pub use models::planar::{Planar, PlanarState};
pub use models::pulse::{PulseShape, Table};
pub use observe::summary::Summary;
pub use solve::config::SolveConfig;
pub use solve::simulate::solve;
