//! One shot's pulse: its shape (rectangular, half-sine, triangular, bore-exp or a
//! tabulated curve), and the smooth pieces F(t) is made of, each as the coefficients of
//! the one branch-free formula the SIMD lanes share.

use std::sync::Arc;

use crate::error::CoreError;
use crate::method::fastmath::Elementary;
use crate::method::simd::F;
use crate::models::device::Gas;

/// The pulse shape of one shot (docs/model.md, "Excitation F(t)").
#[derive(Debug, Clone, PartialEq)]
pub enum PulseShape {
    Rectangular,
    HalfSine,
    Triangular,
    /// In-bore sine rise to the barrel time, then an exponential gas after-effect.
    BoreExp,
    /// A tabulated force-time curve, linearly interpolated.
    Tabulated(Arc<Table>),
}

impl PulseShape {
    /// The shapes' names, the one list (the Python layer reads it from here); the last,
    /// "tabulated", carries its table.
    pub const NAMES: [&'static str; 5] = ["rectangular", "half-sine", "triangular", "bore-exp", "tabulated"];

    /// The shape's name (one of [`PulseShape::NAMES`]).
    pub fn name(&self) -> &'static str {
        let i = match self {
            PulseShape::Rectangular => 0,
            PulseShape::HalfSine => 1,
            PulseShape::Triangular => 2,
            PulseShape::BoreExp => 3,
            PulseShape::Tabulated(_) => 4,
        };
        Self::NAMES[i]
    }

    /// The shape called `name` (one of [`PulseShape::NAMES`], the one place the names are
    /// spelled); "tabulated" takes `table`.
    pub fn from_name(name: &str, table: Option<Table>) -> Result<PulseShape, CoreError> {
        let plain = [PulseShape::Rectangular, PulseShape::HalfSine, PulseShape::Triangular, PulseShape::BoreExp];
        if let Some(shape) = plain.into_iter().find(|s| s.name() == name) {
            return Ok(shape);
        }
        if name == Self::NAMES[4] {
            return table
                .map(|t| PulseShape::Tabulated(Arc::new(t)))
                .ok_or_else(|| CoreError::InvalidInput(format!("shape '{name}' needs `table_t` and `table_f`")));
        }
        let list: Vec<String> = Self::NAMES.iter().map(|n| format!("'{n}'")).collect();
        Err(CoreError::InvalidInput(format!("`shape` must be one of {}, got {name:?}", list.join(", "))))
    }
}

/// A force-time table normalised to unit duration and unit impulse:
/// knots u in [0, 1] (u = 1 at the last knot) and values f with integral f du = 1.
#[derive(Debug, Clone, PartialEq)]
pub struct Table {
    u: Vec<f64>,
    f: Vec<f64>,
}

impl Table {
    /// From measured times `t` (s, strictly increasing, >= 0) and forces `force` (N, >= 0).
    /// Returns the normalised table, the curve's own impulse (N s) and duration t[-1] (s).
    pub fn new(t: &[f64], force: &[f64]) -> Result<(Table, f64, f64), CoreError> {
        if t.len() != force.len() {
            return Err(CoreError::InvalidInput(format!(
                "tabulated pulse: `t` and `force` need equal lengths, got {} and {}",
                t.len(),
                force.len()
            )));
        }
        if t.len() < 2 {
            return Err(CoreError::InvalidInput("tabulated pulse: need at least 2 points".into()));
        }
        for (i, (&ti, &fi)) in t.iter().zip(force).enumerate() {
            if !ti.is_finite() || ti < 0.0 {
                return Err(CoreError::InvalidInput(format!(
                    "tabulated pulse: `t[{i}]` must be finite and >= 0, got {ti}"
                )));
            }
            if !fi.is_finite() || fi < 0.0 {
                return Err(CoreError::InvalidInput(format!(
                    "tabulated pulse: `force[{i}]` must be finite and >= 0, got {fi}"
                )));
            }
            if i > 0 && ti <= t[i - 1] {
                return Err(CoreError::InvalidInput(format!(
                    "tabulated pulse: `t` must be strictly increasing, but t[{i}] = {ti} <= t[{}] = {}",
                    i - 1,
                    t[i - 1]
                )));
            }
        }
        let duration = t[t.len() - 1];
        let impulse: f64 =
            t.windows(2).zip(force.windows(2)).map(|(tw, fw)| 0.5 * (fw[0] + fw[1]) * (tw[1] - tw[0])).sum();
        if !(impulse > 0.0 && impulse.is_finite()) {
            return Err(CoreError::InvalidInput(format!(
                "tabulated pulse: the curve's impulse (its integral) must be finite and > 0, got {impulse}"
            )));
        }
        let u: Vec<f64> = t.iter().map(|&ti| ti / duration).collect();
        let f: Vec<f64> = force.iter().map(|&fi| fi * duration / impulse).collect();
        // Normalising must keep the knots apart and the values finite, or the curve
        // would silently lose (or gain) impulse.
        if let Some(i) = (1..u.len()).find(|&i| !(u[i] > u[i - 1])) {
            return Err(CoreError::InvalidInput(format!(
                "tabulated pulse: knots t[{}] = {} and t[{i}] = {} are too close to resolve relative to the duration {duration} s",
                i - 1,
                t[i - 1],
                t[i]
            )));
        }
        if let Some(i) = f.iter().position(|v| !v.is_finite()) {
            return Err(CoreError::InvalidInput(format!(
                "tabulated pulse: `force[{i}]` = {} is too large relative to the curve's impulse {impulse} N s",
                force[i]
            )));
        }
        Ok((Table { u, f }, impulse, duration))
    }

    pub fn knots(&self) -> (&[f64], &[f64]) {
        (&self.u, &self.f)
    }
}

/// F(t) on one smooth segment, in absolute time t (s).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Piece {
    Zero,
    Constant(f64),
    /// amp * sin(omega (t - t0))
    Sine {
        amp: f64,
        omega: f64,
        t0: f64,
    },
    /// amp * exp(-(t - t0) * rate)
    Exp {
        amp: f64,
        rate: f64,
        t0: f64,
    },
    /// f0 + slope (t - t0)
    Linear {
        f0: f64,
        slope: f64,
        t0: f64,
    },
}

impl Piece {
    /// F(t) (N), through the same unified formula the SIMD lanes use.
    #[inline(always)]
    pub fn force(&self, t: f64) -> f64 {
        self.coeffs().force(t)
    }

    /// The integral of F over [a, b] (N s), in closed form.
    pub fn integral(&self, a: f64, b: f64) -> f64 {
        match *self {
            Piece::Zero => 0.0,
            Piece::Constant(f) => f * (b - a),
            Piece::Sine { amp, omega, t0 } => amp / omega * ((omega * (a - t0)).cos() - (omega * (b - t0)).cos()),
            Piece::Exp { amp, rate, t0 } => amp / rate * ((-(a - t0) * rate).exp() - (-(b - t0) * rate).exp()),
            Piece::Linear { f0, slope, t0 } => f0 * (b - a) + 0.5 * slope * ((b - t0).powi(2) - (a - t0).powi(2)),
        }
    }

    /// The piece as coefficients of the one formula every piece shares.
    pub fn coeffs(&self) -> PieceCoeffs<f64> {
        let zero = PieceCoeffs {
            t0: 0.0,
            c0: 0.0,
            c1: 0.0,
            amp_s: 0.0,
            omega: 0.0,
            amp_e: 0.0,
            rate: 0.0,
            axial: 1.0,
            normal_v: 0.0,
            normal_h: 0.0,
        };
        match *self {
            Piece::Zero => zero,
            Piece::Constant(f) => PieceCoeffs { c0: f, ..zero },
            Piece::Sine { amp, omega, t0 } => PieceCoeffs { t0, amp_s: amp, omega, ..zero },
            Piece::Exp { amp, rate, t0 } => PieceCoeffs { t0, amp_e: amp, rate, ..zero },
            Piece::Linear { f0, slope, t0 } => PieceCoeffs { t0, c0: f0, c1: slope, ..zero },
        }
    }
}

/// Every piece as F = c0 + c1 u + amp_s sin(omega u) + amp_e exp(-rate u), u = t - t0:
/// one branch-free formula (the exp only where amp_e != 0), so lanes on different
/// pieces still share their vector instructions. `axial`, `normal_v` and `normal_h`
/// scale F into the segment's [`Gas`] (1, 0, 0 without a device or in the bore).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PieceCoeffs<T = f64> {
    pub t0: T,
    pub c0: T,
    pub c1: T,
    pub amp_s: T,
    pub omega: T,
    pub amp_e: T,
    pub rate: T,
    pub axial: T,
    pub normal_v: T,
    pub normal_h: T,
}

impl<T: Elementary> PieceCoeffs<T> {
    #[inline(always)]
    pub fn force(&self, t: T) -> T {
        let u = t - self.t0;
        // Most steps fall between pulses: skip the sine when no lane is on one.
        // (amp_s = 0 there, so the skipped term is an exact zero either way.)
        let sine = if self.amp_s.any_nonzero() { self.amp_s * (self.omega * u).sin_cos().0 } else { T::splat(0.0) };
        self.c0 + self.c1 * u + sine + T::exp_decay(self.amp_e, u, self.rate)
    }

    /// The gas forces at t: F scaled by the segment's multipliers (exactly F and zeros
    /// without a device: x 1 and x 0 are exact).
    #[inline(always)]
    pub fn gas(&self, t: T) -> Gas<T> {
        let f = self.force(t);
        Gas { axial: f * self.axial, normal_v: f * self.normal_v, normal_h: f * self.normal_h }
    }
}

impl PieceCoeffs {
    /// Whether F is the same at every time (c1, amp_s and amp_e zero).
    pub fn is_constant(&self) -> bool {
        self.c1 == 0.0 && self.amp_s == 0.0 && self.amp_e == 0.0
    }
}

impl<const L: usize> PieceCoeffs<F<L>> {
    pub fn zeros() -> Self {
        let z = F([0.0; L]);
        PieceCoeffs {
            t0: z,
            c0: z,
            c1: z,
            amp_s: z,
            omega: z,
            amp_e: z,
            rate: z,
            axial: F([1.0; L]),
            normal_v: z,
            normal_h: z,
        }
    }

    pub fn set_lane(&mut self, l: usize, p: &PieceCoeffs<f64>) {
        self.t0.0[l] = p.t0;
        self.c0.0[l] = p.c0;
        self.c1.0[l] = p.c1;
        self.amp_s.0[l] = p.amp_s;
        self.omega.0[l] = p.omega;
        self.amp_e.0[l] = p.amp_e;
        self.rate.0[l] = p.rate;
        self.axial.0[l] = p.axial;
        self.normal_v.0[l] = p.normal_v;
        self.normal_h.0[l] = p.normal_h;
    }

    pub fn lane(&self, l: usize) -> PieceCoeffs<f64> {
        PieceCoeffs {
            t0: self.t0.0[l],
            c0: self.c0.0[l],
            c1: self.c1.0[l],
            amp_s: self.amp_s.0[l],
            omega: self.omega.0[l],
            amp_e: self.amp_e.0[l],
            rate: self.rate.0[l],
            axial: self.axial.0[l],
            normal_v: self.normal_v.0[l],
            normal_h: self.normal_h.0[l],
        }
    }
}
