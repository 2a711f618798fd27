//! How gravity enters a model (docs/model.md, "Gravity modes"): a choice of both models
//! and of every solve, so it lives beside them rather than in the planar model.

use crate::error::CoreError;

/// How gravity enters the model (docs/model.md, "Gravity modes").
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Gravity {
    /// Gravity acts, and a constant muscle preload makes rest at (X0, theta0) an equilibrium.
    Compensated,
    /// The paper's potential as printed: the weapon sags under gravity.
    Raw,
    /// g = 0 and no preload.
    Off,
}

impl Gravity {
    /// Every mode and its name, the one list (the Python layer reads it from here).
    pub const ALL: [(Gravity, &'static str); 3] =
        [(Gravity::Compensated, "compensated"), (Gravity::Raw, "raw"), (Gravity::Off, "off")];

    pub fn from_name(name: &str) -> Result<Self, CoreError> {
        crate::error::choose("gravity", name, &Self::ALL)
    }

    pub fn name(self) -> &'static str {
        Self::ALL.iter().find(|(g, _)| *g == self).map(|(_, n)| *n).expect("every mode is in ALL")
    }
}
