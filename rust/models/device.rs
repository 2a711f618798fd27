//! A muzzle device on the gas jet, and the gas forces a model receives: along the bore
//! and the device ports' normal forces.

use crate::error::CoreError;
use crate::method::fastmath::Elementary;

/// A muzzle device on the gas jet (MODEL.md "Muzzle devices"): the weapon receives
/// (1 - eta) of the jet's force along the bore, and the ports' normal forces
/// kappa_v F_jet (gas thrown up pushes the muzzle down) and kappa_h F_jet (gas thrown to
/// the shooter's right pushes the muzzle left). All zero: a bare muzzle.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Device {
    /// Axial efficiency eta (1): 0 bare, 0.2-0.5 brakes, > 1 a brake that throws gas back.
    pub eta: f64,
    /// Vertical port fraction kappa_v (1), in [-1, 1].
    pub kappa_v: f64,
    /// Lateral port fraction kappa_h (1), in [-1, 1].
    pub kappa_h: f64,
}

/// Largest axial efficiency accepted: a brake that throws all the jet back at the
/// jet's own speed gives eta = 2.
pub const MAX_ETA: f64 = 2.0;

impl Device {
    /// A bare muzzle: the jet acts on the weapon as the in-bore gas does.
    pub fn is_bare(&self) -> bool {
        self.eta == 0.0 && self.kappa_v == 0.0 && self.kappa_h == 0.0
    }

    pub fn validate(&self) -> Result<(), CoreError> {
        if !(self.eta >= 0.0 && self.eta <= MAX_ETA) {
            return Err(CoreError::value("eta", self.eta, "in [0, 2] (1 = all the jet's axial force cancelled)"));
        }
        for (name, v) in [("kappa_v", self.kappa_v), ("kappa_h", self.kappa_h)] {
            if !(v.abs() <= 1.0) {
                return Err(CoreError::value(name, v, "in [-1, 1] (a fraction of the jet's force)"));
            }
        }
        Ok(())
    }

    /// The multipliers of F on a segment: (axial, normal_v, normal_h); in the bore (1, 0, 0).
    pub(crate) fn multipliers(&self, jet: bool) -> (f64, f64, f64) {
        if jet && !self.is_bare() {
            (1.0 - self.eta, self.kappa_v, self.kappa_h)
        } else {
            (1.0, 0.0, 0.0)
        }
    }
}

/// The gas forces on the weapon at one time (N): along the bore (pushing it back) and the
/// device's normal forces, vertical (pushing the muzzle down) and lateral (pushing it left).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Gas<T = f64> {
    pub axial: T,
    pub normal_v: T,
    pub normal_h: T,
}

impl<T: Elementary> Gas<T> {
    /// A plain axial force F (no device).
    pub fn axial(force: T) -> Self {
        Gas { axial: force, normal_v: T::splat(0.0), normal_h: T::splat(0.0) }
    }
}

impl Gas {
    /// Whether `other` is the same forces to the bit (signed zeros told apart).
    pub fn same_bits(&self, other: &Gas) -> bool {
        let bits = |g: &Gas| [g.axial.to_bits(), g.normal_v.to_bits(), g.normal_h.to_bits()];
        bits(self) == bits(other)
    }
}
