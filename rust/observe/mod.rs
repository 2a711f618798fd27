//! What a solve records, written once for every model: the running peaks and the
//! shoulder's loads along a trajectory (`track`, `loads`), the shot angles at each
//! muzzle exit (`shots`) and the per-solve summary with the result schema that the
//! binding exports (`summary`), and what the operating group did in a cycling solve
//! (`cycle`). Observers read a model only through
//! [`crate::models::dynamics::Dynamics`]; they never drive an integration.

pub mod cycle;
pub mod loads;
pub mod shots;
pub mod summary;
pub mod track;
