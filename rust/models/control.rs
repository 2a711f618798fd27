//! The shooter's active aim control (MODEL.md "The shooter's active control"): delayed,
//! saturated PD torques about pitch and yaw,
//!     T(t) = -clip(Kp (q(t - tau_c) - q0) + Kd q_dot(t - tau_c), +-Tmax),
//! added to Q_theta and Q_psi. This module is the control law only; where the delayed
//! state comes from (the integrator's own dense output) is [`crate::method::history`]'s.

use crate::error::{non_negative, CoreError};

/// Largest reaction delay accepted (s): ten times the slowest human reaction; the
/// history the delay needs grows with it.
pub const MAX_TAU_C: f64 = 10.0;

/// The gains and saturation of one axis.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Axis {
    /// Proportional gain Kp (N m/rad).
    pub kp: f64,
    /// Derivative gain Kd (N m s/rad).
    pub kd: f64,
    /// Saturation Tmax (N m), infinity for none.
    pub tmax: f64,
}

impl Default for Axis {
    /// Passive: no gains, no saturation.
    fn default() -> Self {
        Axis { kp: 0.0, kd: 0.0, tmax: f64::INFINITY }
    }
}

impl Axis {
    /// Any gain: the axis acts.
    pub fn is_active(&self) -> bool {
        self.kp != 0.0 || self.kd != 0.0
    }

    /// The torque (N m) from the delayed deviation `dev` (rad) and rate `rate` (rad/s).
    /// A zero torque is -0.0: adding it to a force is exact for every value (x + -0 = x,
    /// -0 included), so a passive lane beside active ones keeps its bits.
    #[inline(always)]
    pub fn torque(&self, dev: f64, rate: f64) -> f64 {
        let u = self.kp * dev + self.kd * rate;
        let t = -u.clamp(-self.tmax, self.tmax);
        if t == 0.0 {
            -0.0
        } else {
            t
        }
    }

    /// Domain checks, naming the fields `names` = (Kp, Kd, Tmax).
    pub fn validate(&self, names: [&'static str; 3]) -> Result<(), CoreError> {
        non_negative(names[0], self.kp)?;
        non_negative(names[1], self.kd)?;
        if !(self.tmax > 0.0) {
            return Err(CoreError::value(names[2], self.tmax, "> 0 (N m; inf for no saturation)"));
        }
        Ok(())
    }
}

/// The shooter's aim control: the reaction delay and the two axes (a model without
/// yaw leaves `yaw` passive).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AimControl {
    /// Reaction delay tau_c (s).
    pub tau_c: f64,
    pub pitch: Axis,
    pub yaw: Axis,
}

impl Default for AimControl {
    /// MODEL.md's default: passive, with a delay of 0.2 s waiting for gains.
    fn default() -> Self {
        AimControl { tau_c: 0.2, pitch: Axis::default(), yaw: Axis::default() }
    }
}

impl AimControl {
    /// Either axis acts: the solve is a delay differential equation.
    pub fn is_active(&self) -> bool {
        self.pitch.is_active() || self.yaw.is_active()
    }

    pub fn validate_tau(tau_c: f64) -> Result<(), CoreError> {
        if !(tau_c > 0.0 && tau_c <= MAX_TAU_C) {
            return Err(CoreError::value("tau_c", tau_c, "in (0, 10] s (the reaction delay)"));
        }
        Ok(())
    }
}

/// The aim error past which a controlled solve is called unstable (rad): no
/// shoulder-fired aim survives a deviation of a radian (57 degrees), while the paper's
/// passive shooter climbs 0.03 rad; an unstable delayed loop grows past it
/// exponentially, long before its state overflows.
pub const UNSTABLE_AIM_ERROR: f64 = 1.0;

/// The shooter's aim torques at one time (N m), about pitch and yaw: inputs of a model's
/// right-hand side beside the gas forces.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Aim<T = f64> {
    pub pitch: T,
    pub yaw: T,
}
