//! Model parameters (Table 1 of the paper, SI units, angles in radians).

use crate::error::{non_negative, positive, CoreError};
use crate::models::control::{AimControl, Axis};

/// Number of parameters and the column order of a batch parameter matrix.
pub const N_PARAMS: usize = 20;
pub const PARAM_NAMES: [&str; N_PARAMS] = [
    "MA",
    "MB",
    "IA",
    "IB",
    "K1",
    "K2",
    "C1",
    "C2",
    "L0",
    "delta0",
    "X0",
    "delta",
    "delta_p",
    "theta0",
    "g",
    "Lm",
    "tau_c",
    "Kp_theta",
    "Kd_theta",
    "Tmax_theta",
];

/// The man-gun parameters. All SI: kg, kg m^2, N/m, N m/rad, N s/m, N m s/rad, m, rad, m/s^2.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Params {
    /// Weapon mass M_A (kg).
    pub ma: f64,
    /// Equivalent arm mass M_B (kg).
    pub mb: f64,
    /// Weapon moment of inertia about its centroid I_A (kg m^2).
    pub ia: f64,
    /// Arm moment of inertia about its centroid I_B (kg m^2).
    pub ib: f64,
    /// Shoulder recoil stiffness K1 (N/m).
    pub k1: f64,
    /// Pitch stiffness K2 (N m/rad).
    pub k2: f64,
    /// Shoulder recoil damping C1 (N s/m).
    pub c1: f64,
    /// Pitch damping C2 (N m s/rad).
    pub c2: f64,
    /// Arm centroid along the bore L0 (m).
    pub l0: f64,
    /// Arm centroid across the bore delta0 (m).
    pub delta0: f64,
    /// Weapon centroid rest position along the bore X0 (m).
    pub x0: f64,
    /// Weapon centroid across the bore delta (m).
    pub delta: f64,
    /// Lever arm of the gas force about O, delta' (m).
    pub delta_p: f64,
    /// Aim (rest) pitch angle theta0 (rad).
    pub theta0: f64,
    /// Gravitational acceleration g (m/s^2).
    pub g: f64,
    /// Weapon centroid to muzzle along the bore, Lm (m): the muzzle point's lever arm.
    pub lm: f64,
    /// The shooter's reaction delay tau_c (s).
    pub tau_c: f64,
    /// The pitch axis of the delayed aim control: Kp_theta (N m/rad), Kd_theta
    /// (N m s/rad), Tmax_theta (N m); gains 0 are the passive shooter.
    pub pitch_control: Axis,
}

/// Degrees per radian: a per-degree value times this is per radian (Python's `DEG` is
/// its inverse, radians per degree, as `math.radians` is).
const DEG_PER_RAD: f64 = 180.0 / std::f64::consts::PI;

/// Largest |length| accepted (m): its rounding (1e-13 m) still resolves a recoil of a
/// micrometre to seven digits.
pub const MAX_LENGTH: f64 = 1e3;
/// Largest gravity accepted (m/s^2): above it the compensated mode's preload and the
/// gravity torque cancel to fewer digits than the pitch dynamics need.
pub const MAX_G: f64 = 1e4;

fn within(name: &'static str, value: f64, limit: f64, reason: &'static str) -> Result<f64, CoreError> {
    if value.abs() <= limit {
        Ok(value)
    } else {
        Err(CoreError::value(name, value, reason))
    }
}

impl Default for Params {
    /// Table 1 of the paper, K2 and C2 converted from per degree to per radian.
    fn default() -> Self {
        Params {
            ma: 4.5,
            mb: 7.5,
            ia: 0.2056,
            ib: 0.6349,
            k1: 2000.0,
            k2: 0.96 * DEG_PER_RAD,
            c1: 300.0,
            c2: 1.13 * DEG_PER_RAD,
            l0: 0.4,
            delta0: 0.02,
            x0: 0.205,
            delta: 0.02,
            delta_p: 0.02,
            theta0: 0.0,
            g: 9.81,
            lm: 0.5,
            tau_c: AimControl::default().tau_c,
            pitch_control: Axis::default(),
        }
    }
}

impl Params {
    /// The force the weapon puts on the shoulder (N, positive pushing it back) at recoil
    /// coordinate x (m) and velocity x_dot (m/s): K1 (X0 - x) - C1 x_dot.
    #[inline(always)]
    pub fn shoulder_force(&self, x: f64, xd: f64) -> f64 {
        shoulder_force(self.k1, self.c1, self.x0, x, xd)
    }

    /// Build from a row in [`PARAM_NAMES`] order, validating every field.
    pub fn from_slice(row: &[f64]) -> Result<Self, CoreError> {
        let p = Self::from_slice_unchecked(row)?;
        p.validate()?;
        Ok(p)
    }

    /// Build from a row without the domain checks (only its length is checked), for
    /// rows validated before.
    pub(crate) fn from_slice_unchecked(row: &[f64]) -> Result<Self, CoreError> {
        if row.len() != N_PARAMS {
            return Err(CoreError::InvalidInput(format!(
                "a parameter row needs {N_PARAMS} values ({}), got {}",
                PARAM_NAMES.join(", "),
                row.len()
            )));
        }
        let p = Params {
            ma: row[0],
            mb: row[1],
            ia: row[2],
            ib: row[3],
            k1: row[4],
            k2: row[5],
            c1: row[6],
            c2: row[7],
            l0: row[8],
            delta0: row[9],
            x0: row[10],
            delta: row[11],
            delta_p: row[12],
            theta0: row[13],
            g: row[14],
            lm: row[15],
            tau_c: row[16],
            pitch_control: Axis { kp: row[17], kd: row[18], tmax: row[19] },
        };
        Ok(p)
    }

    pub fn to_array(&self) -> [f64; N_PARAMS] {
        [
            self.ma,
            self.mb,
            self.ia,
            self.ib,
            self.k1,
            self.k2,
            self.c1,
            self.c2,
            self.l0,
            self.delta0,
            self.x0,
            self.delta,
            self.delta_p,
            self.theta0,
            self.g,
            self.lm,
            self.tau_c,
            self.pitch_control.kp,
            self.pitch_control.kd,
            self.pitch_control.tmax,
        ]
    }

    /// Domain checks: positive masses and inertias, non-negative springs, dampers
    /// and gravity, finite geometry, and a positive definite mass matrix at rest.
    pub fn validate(&self) -> Result<(), CoreError> {
        positive("MA", self.ma)?;
        positive("MB", self.mb)?;
        positive("IA", self.ia)?;
        positive("IB", self.ib)?;
        non_negative("K1", self.k1)?;
        non_negative("K2", self.k2)?;
        non_negative("C1", self.c1)?;
        non_negative("C2", self.c2)?;
        // Beyond these limits the model's small motions (mm, mrad) would vanish in the
        // rounding of x = X0 + recoil or theta = theta0 + pitch: an error, not zeros.
        for (name, v) in [
            ("L0", self.l0),
            ("delta0", self.delta0),
            ("X0", self.x0),
            ("delta", self.delta),
            ("delta_p", self.delta_p),
        ] {
            within(name, v, MAX_LENGTH, "finite with |value| <= 1000 m")?;
        }
        within(
            "theta0",
            self.theta0,
            std::f64::consts::FRAC_PI_2,
            "finite with |theta0| <= pi/2 rad (aim between straight down and straight up)",
        )?;
        positive("Lm", self.lm)?;
        within("Lm", self.lm, MAX_LENGTH, "finite, > 0 and <= 1000 m")?;
        non_negative("g", self.g)?;
        within("g", self.g, MAX_G, "finite and <= 1e4 m/s^2 (1000 g)")?;
        AimControl::validate_tau(self.tau_c)?;
        self.pitch_control.validate(["Kp_theta", "Kd_theta", "Tmax_theta"])?;
        // det M / (MA a22) = 1 - MA delta^2 / a22; with positive masses and inertias it is
        // > 0 analytically, but overflow or cancellation in extreme inputs can break that.
        let a22 = self.ia
            + self.ib
            + self.ma * (self.x0 * self.x0 + self.delta * self.delta)
            + self.mb * (self.l0 * self.l0 + self.delta0 * self.delta0);
        let rel_det = 1.0 - self.ma * self.delta * self.delta / a22;
        // The right-hand side divides by det M itself: it must not overflow either.
        let det = self.ma * a22 - (self.ma * self.delta).powi(2);
        if !(a22.is_finite() && det.is_finite() && rel_det > 1e-12) {
            return Err(CoreError::InvalidInput(format!(
                "the mass matrix is not positive definite at rest (a22 = {a22}, \
                 1 - MA delta^2 / a22 = {rel_det}); check MA, IA, IB, X0, delta, L0, delta0"
            )));
        }
        Ok(())
    }
}

/// The force the weapon puts on the shoulder (N, positive pushing it back):
/// K1 (X0 - x) - C1 x_dot, at recoil coordinate x (m) and velocity x_dot (m/s).
#[inline(always)]
pub fn shoulder_force(k1: f64, c1: f64, x0: f64, x: f64, xd: f64) -> f64 {
    k1 * (x0 - x) - c1 * xd
}
