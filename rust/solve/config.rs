//! What a solve is asked for, shared by the lane engine and its front ends (one
//! trajectory, a batch) and imported by both from here.

use crate::error::{positive, CoreError};
use crate::method::rk::Options;
use crate::models::burst::Burst;
use crate::models::gravity::Gravity;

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
        // The default burst's own end (0.3 s), the Python layer's default for it too.
        let b = Burst::default();
        SolveConfig {
            t_end: Burst::t_end_after(b.rounds, b.rate_rpm),
            gravity: Gravity::Compensated,
            opts: Options::default(),
        }
    }
}

/// The loosest relative tolerance that still resolves a burst: above it the step control
/// accepts steps across whole pulses and returns numbers of no accuracy as a success.
pub const MAX_RTOL: f64 = 0.1;
/// The loosest absolute tolerance: the state's own scale (a burst's recoil is millimetres,
/// its pitch milliradians); above it the error control cannot see the motion at all.
pub const MAX_ATOL: f64 = 1e-3;

impl SolveConfig {
    pub fn validate(&self) -> Result<(), CoreError> {
        positive("t_end", self.t_end)?;
        positive("rtol", self.opts.rtol)?;
        positive("atol", self.opts.atol)?;
        if self.opts.rtol > MAX_RTOL {
            return Err(CoreError::value("rtol", self.opts.rtol, "<= 0.1 (a looser tolerance cannot resolve a burst)"));
        }
        if self.opts.atol > MAX_ATOL {
            return Err(CoreError::value(
                "atol",
                self.opts.atol,
                "<= 1e-3 (the state's own scale: mm of recoil, mrad of pitch)",
            ));
        }
        if self.opts.max_steps == 0 {
            return Err(CoreError::value("max_steps", 0.0, ">= 1"));
        }
        Ok(())
    }
}
