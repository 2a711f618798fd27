//! The solve front ends: what a solve is asked for (`config`), the SIMD lane engine
//! (`lanes`), one trajectory (`simulate`), a batch on a thread pool (`batch`, `pool`), and
//! what a delayed aim control adds to a trajectory (`delay`, and its breakpoints, `walk`).
//! They combine a model with the method; they know neither Python nor a model's equations.

pub mod batch;
pub mod config;
pub mod cycle;
pub mod cycle_batch;
pub mod cycle_chamber;
pub mod cycle_events;
pub mod cycle_forcing;
pub mod cycle_lanes;
pub mod cycle_levels;
pub mod cycle_pass;
pub mod cycle_record;
pub mod cycle_restarts;
pub mod cycle_rhs;
pub mod delay;
pub mod lanes;
pub mod pool;
pub mod simulate;
pub mod walk;
