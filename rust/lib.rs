//! shoulderfire: the man-gun model of shoulder-supported automatic fire.
//!
//! A pure Rust core in five layers, each a folder, each using only those below it:
//! [`method`] (the integrator, no physics), [`models`] (the physics: pure dynamics),
//! [`observe`] (what a solve records, written once for every model, and the result
//! schema), [`impact`] (hit statistics at the target) and [`solve`] (the front ends:
//! one trajectory, lanes, batches). The Python binding (`binding/`) sits on
//! top, behind the `python` cargo feature. `error` is shared by all. The modules are
//! re-exported at the crate root (`crate::rk`, `crate::planar`, ...), so paths stay short;
//! tests/project/test_layers.py checks that no module uses a layer above its own.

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

pub use impact::hits;
pub use method::{fastmath, history, rk, simd, stepcontrol, tableau};
pub use models::{coeffs, control, dynamics, excitation, gravity, params, planar, spatial};
pub use observe::{loads, shots, summary, track};
pub use solve::{batch, config, delay, lanes, pool, simulate, walk};

pub use config::SolveConfig;
pub use error::CoreError;
pub use excitation::{Burst, PulseShape, Table};
pub use gravity::Gravity;
pub use params::Params;
pub use planar::{Planar, PlanarState};
pub use rk::{Options, Stats, Status};
pub use simulate::solve;
pub use summary::Summary;
