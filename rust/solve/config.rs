//! What a solve is asked for, shared by the lane engine and its front ends (one
//! trajectory, a batch) and imported by both from here.

use crate::error::{positive, CoreError};
use crate::gravity::Gravity;
use crate::rk::Options;

/// Settings shared by every trajectory of a solve or batch.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SolveConfig {
    /// End of the simulation (s).
    pub t_end: f64,
    pub gravity: Gravity,
    pub opts: Options,
}

impl Default for SolveConfig {
    fn default() -> Self {
        SolveConfig { t_end: 0.3, gravity: Gravity::Compensated, opts: Options::default() }
    }
}

impl SolveConfig {
    pub fn validate(&self) -> Result<(), CoreError> {
        positive("t_end", self.t_end)?;
        positive("rtol", self.opts.rtol)?;
        positive("atol", self.opts.atol)?;
        if self.opts.max_steps == 0 {
            return Err(CoreError::value("max_steps", 0.0, ">= 1"));
        }
        Ok(())
    }
}
