//! The propellant-gas force F(t): a burst of identical shots, each a pulse scaled to
//! its impulse. The burst is cut into segments on which F is smooth, so the
//! integrator can stop exactly at every pulse start, end, kink and table knot.
//! A muzzle device ([`Device`]) acts on the part of each pulse after muzzle exit, the
//! gas jet: the force a model receives is the [`Gas`] of a segment, its axial part and
//! the normal forces of the device's ports.

use std::f64::consts::PI;
use std::sync::Arc;

use crate::error::{non_negative, positive, CoreError};
use crate::fastmath::Elementary;
use crate::simd::F;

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
    fn multipliers(&self, jet: bool) -> (f64, f64, f64) {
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

/// A time interval [t0, t1] (s) on which F(t) is the smooth `piece`; `jet` if it lies
/// after its shot's muzzle exit (the gas jet a device acts on); `continues` if it carries
/// on the previous segment's piece, split at muzzle exit only because a device's forces
/// start there: the integrator then keeps its step size instead of estimating a new one.
/// `slot` says which part of its shot it is (0: the force-free gap before a shot, or the
/// tail; i + 1: the shot's piece i), so that a burst's like segments can be told apart.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Segment {
    pub t0: f64,
    pub t1: f64,
    pub piece: Piece,
    pub jet: bool,
    pub continues: bool,
    pub slot: usize,
}

impl Segment {
    /// The coefficients of the segment's gas forces under `device`.
    pub fn coeffs(&self, device: &Device) -> PieceCoeffs<f64> {
        let (axial, normal_v, normal_h) = device.multipliers(self.jet);
        PieceCoeffs { axial, normal_v, normal_h, ..self.piece.coeffs() }
    }
}

/// A burst of `rounds` identical shots at a cyclic rate.
#[derive(Debug, Clone, PartialEq)]
pub struct Burst {
    pub rounds: usize,
    /// Cyclic rate (rounds per minute).
    pub rate_rpm: f64,
    /// Recoil impulse per shot J (N s).
    pub impulse: f64,
    /// Pulse duration tau (s).
    pub duration: f64,
    /// Time from shot start to muzzle exit t_b (s); also the bore-exp kink.
    pub barrel_time: f64,
    pub shape: PulseShape,
    /// Muzzle velocity v0 of the bullets relative to the weapon (m/s): their launch.
    pub muzzle_velocity: f64,
    /// The muzzle device on the gas jet (bare by default).
    pub device: Device,
    /// Bore-exp only: the impulse of the in-bore part (N s), the rest being the jet's;
    /// None: one continuous pulse (the in-bore and jet parts meet at the same force).
    pub bore_impulse: Option<f64>,
}

/// The default muzzle velocity (m/s): MODEL.md's 5.56 mm bullet.
pub const DEFAULT_MUZZLE_VELOCITY: f64 = 915.0;
/// Largest muzzle velocity accepted (m/s): far above any firearm, below where the launch's
/// small-angle arithmetic would matter.
pub const MAX_MUZZLE_VELOCITY: f64 = 1e4;
/// Smallest muzzle velocity accepted (m/s): the bullet leaves the muzzle at this speed plus
/// the weapon's own (recoil about -1.3 m/s, the muzzle's pitch rate times its lever): well
/// below 50 m/s that sum can point backwards (a launch angle near pi); no firearm is there.
pub const MIN_MUZZLE_VELOCITY: f64 = 50.0;

impl Default for Burst {
    /// docs/model.md defaults: 3 rounds at 600 rpm, 6 N s half-sine pulses of 3 ms.
    fn default() -> Self {
        Burst {
            rounds: 3,
            rate_rpm: 600.0,
            impulse: 6.0,
            duration: 3e-3,
            barrel_time: 1e-3,
            shape: PulseShape::HalfSine,
            muzzle_velocity: DEFAULT_MUZZLE_VELOCITY,
            device: Device::default(),
            bore_impulse: None,
        }
    }
}

impl Burst {
    /// Time between shot starts (s).
    pub fn period(&self) -> f64 {
        60.0 / self.rate_rpm
    }

    /// Start time of shot k (s).
    pub fn shot_time(&self, k: usize) -> f64 {
        k as f64 * self.period()
    }

    /// Start time of the shot after shot k (s); infinity after the last shot.
    pub fn next_shot_start(&self, k: usize) -> f64 {
        if k + 1 < self.rounds {
            self.shot_time(k + 1)
        } else {
            f64::INFINITY
        }
    }

    /// Muzzle exit of shot k (s): its start plus the barrel time.
    pub fn muzzle_exit(&self, k: usize) -> f64 {
        self.shot_time(k) + self.barrel_time
    }

    pub fn validate(&self) -> Result<(), CoreError> {
        if self.rounds < 1 {
            return Err(CoreError::value("rounds", self.rounds as f64, ">= 1"));
        }
        positive("rate_rpm", self.rate_rpm)?;
        non_negative("impulse", self.impulse)?;
        positive("duration", self.duration)?;
        non_negative("barrel_time", self.barrel_time)?;
        let period = self.period();
        if self.rounds > 1 && self.duration > period {
            return Err(CoreError::InvalidInput(format!(
                "`duration` ({} s) is longer than the shot period 60/rate_rpm ({} s): pulses would overlap",
                self.duration, period
            )));
        }
        if self.rounds > 1 && self.barrel_time >= period {
            return Err(CoreError::InvalidInput(format!(
                "`barrel_time` ({} s) must be shorter than the shot period 60/rate_rpm ({} s)",
                self.barrel_time, period
            )));
        }
        if self.shape == PulseShape::BoreExp && !(self.barrel_time > 0.0 && self.barrel_time < self.duration) {
            return Err(CoreError::InvalidInput(format!(
                "bore-exp pulse: `barrel_time` ({} s) must lie strictly inside (0, duration = {} s)",
                self.barrel_time, self.duration
            )));
        }
        if !(self.muzzle_velocity >= MIN_MUZZLE_VELOCITY && self.muzzle_velocity <= MAX_MUZZLE_VELOCITY) {
            return Err(CoreError::value(
                "muzzle_velocity",
                self.muzzle_velocity,
                "in [50, 1e4] m/s (slower, the weapon's own motion can turn the launch backwards)",
            ));
        }
        self.device.validate()?;
        if let Some(jb) = self.bore_impulse {
            if self.shape != PulseShape::BoreExp {
                return Err(CoreError::InvalidInput(
                    "`bore_impulse` (the in-bore part of the impulse) needs the bore-exp shape".into(),
                ));
            }
            if !(jb >= 0.0 && jb <= self.impulse) {
                return Err(CoreError::value("bore_impulse", jb, "in [0, impulse]"));
            }
        }
        self.check_resolvable()
    }

    /// Number of smooth pieces in one shot's pulse.
    fn pieces_per_shot(&self) -> usize {
        match &self.shape {
            PulseShape::Rectangular | PulseShape::HalfSine => 1,
            PulseShape::Triangular | PulseShape::BoreExp => 2,
            PulseShape::Tabulated(table) => {
                let (u, _) = table.knots();
                u.len() - 1 + usize::from(u[0] > 0.0)
            }
        }
    }

    /// Piece `i` of the shot starting at `start` (s): (u0, u1, piece), u in s from
    /// the shot start; None past the last piece. O(1) for every shape, so a lane
    /// walks a burst of any length without storing its segments.
    fn shot_piece(&self, i: usize, start: f64) -> Option<(f64, f64, Piece)> {
        let (j, tau) = (self.impulse, self.duration);
        match &self.shape {
            PulseShape::Rectangular => (i == 0).then(|| (0.0, tau, Piece::Constant(j / tau))),
            PulseShape::HalfSine => {
                (i == 0).then(|| (0.0, tau, Piece::Sine { amp: PI * j / (2.0 * tau), omega: PI / tau, t0: start }))
            }
            PulseShape::Triangular => {
                let peak = 2.0 * j / tau;
                let slope = peak / (0.5 * tau);
                match i {
                    0 => Some((0.0, 0.5 * tau, Piece::Linear { f0: 0.0, slope, t0: start })),
                    1 => Some((0.5 * tau, tau, Piece::Linear { f0: peak, slope: -slope, t0: start + 0.5 * tau })),
                    _ => None,
                }
            }
            PulseShape::BoreExp => {
                let tb = self.barrel_time;
                let b = (tau - tb) / 5.0;
                let (rise, decay) = (2.0 * tb / PI, b * (1.0 - (-(tau - tb) / b).exp()));
                // One continuous pulse of integral J, or each part scaled to its own impulse.
                let (fg_bore, fg_jet) = match self.bore_impulse {
                    None => {
                        let fg = j / (rise + decay);
                        (fg, fg)
                    }
                    Some(jb) => (jb / rise, (j - jb) / decay),
                };
                match i {
                    0 => Some((0.0, tb, Piece::Sine { amp: fg_bore, omega: PI / (2.0 * tb), t0: start })),
                    1 => Some((tb, tau, Piece::Exp { amp: fg_jet, rate: 1.0 / b, t0: start + tb })),
                    _ => None,
                }
            }
            PulseShape::Tabulated(table) => {
                let (u, f) = table.knots();
                let lead = usize::from(u[0] > 0.0);
                if lead == 1 && i == 0 {
                    return Some((0.0, u[0] * tau, Piece::Zero));
                }
                let k = i - lead;
                if k + 1 >= u.len() {
                    return None;
                }
                let scale_f = j / tau;
                let (ua, ub) = (u[k] * tau, u[k + 1] * tau);
                let (fa, fb) = (f[k] * scale_f, f[k + 1] * scale_f);
                Some((ua, ub, Piece::Linear { f0: fa, slope: (fb - fa) / (ub - ua), t0: start + ua }))
            }
        }
    }

    /// The contiguous smooth segments covering [0, t_end] (s), generated lazily:
    /// memory does not grow with the number of rounds.
    pub fn segments(&self, t_end: f64) -> Segments<'_> {
        Segments { burst: self, t_end, cursor: SegmentCursor::default() }
    }

    /// Fill `out` with the segments covering [0, t_end] (s), reusing its allocation.
    pub fn segments_into(&self, t_end: f64, out: &mut Vec<Segment>) {
        out.clear();
        out.extend(self.segments(t_end));
    }

    /// An upper bound on the number of segments in [0, t_end].
    fn segment_count_bound(&self, t_end: f64) -> usize {
        let shots =
            ((t_end / self.period()).max(0.0).min(usize::MAX as f64) as usize).saturating_add(1).min(self.rounds);
        shots.saturating_mul(self.pieces_per_shot() + 2).saturating_add(1)
    }

    /// Every breakpoint in [0, t_end]: pulse starts, ends, kinks and table knots (s).
    pub fn breakpoints(&self, t_end: f64) -> Result<Vec<f64>, CoreError> {
        let mut bp = crate::error::try_vec_with_capacity("breakpoints", self.segment_count_bound(t_end))?;
        let mut last = None;
        for s in self.segments(t_end) {
            bp.push(s.t0);
            last = Some(s.t1);
        }
        bp.extend(last);
        Ok(bp)
    }

    /// F(t) (N) at one time: at a discontinuity the value of the segment starting
    /// there (right limit), 0 outside [0, t_end]. O(log pieces): the shot from the
    /// time, the piece by bisection.
    pub fn force_at(&self, t: f64, t_end: f64) -> f64 {
        if !(t >= 0.0 && t <= t_end) {
            return 0.0;
        }
        // The last shot starting at or before t (shot_time is k * period exactly).
        let period = self.period();
        let mut k = ((t / period).floor().max(0.0).min((self.rounds - 1) as f64)) as usize;
        while k > 0 && self.shot_time(k) > t {
            k -= 1;
        }
        while k + 1 < self.rounds && self.shot_time(k + 1) <= t {
            k += 1;
        }
        let start = self.shot_time(k);
        if start > t {
            return 0.0;
        }
        let next_start = self.next_shot_start(k);
        let n = self.pieces_per_shot();
        // The last piece whose start is at or before t.
        let (mut i, mut hi) = (0, n);
        while i < hi {
            let mid = i + (hi - i) / 2;
            if self.shot_piece(mid, start).is_some_and(|(u0, _, _)| start + u0 <= t) {
                i = mid + 1;
            } else {
                hi = mid;
            }
        }
        if i == 0 {
            return 0.0;
        }
        let (_, u1, piece) = self.shot_piece(i - 1, start).expect("i - 1 < pieces");
        let end = (start + u1).min(next_start).min(t_end);
        // At the piece's end the zero gap after it starts (right limit), unless the
        // piece ends the whole interval.
        if t < end || (t == end && end == t_end) {
            piece.force(t)
        } else {
            0.0
        }
    }

    /// F(t) (N) at arbitrary times, for plotting and tests (see [`Burst::force_at`]).
    pub fn force_many(&self, t: &[f64], t_end: f64) -> Result<Vec<f64>, CoreError> {
        let mut out = crate::error::try_vec_with_capacity("force values", t.len())?;
        out.extend(t.iter().map(|&ti| self.force_at(ti, t_end)));
        Ok(out)
    }

    /// The impulse (N s) that shot k's pieces deliver once their ends are rounded to
    /// floating-point times (without the cut at t_end).
    fn delivered_impulse(&self, k: usize) -> f64 {
        let start = self.shot_time(k);
        let next_start = self.next_shot_start(k);
        let mut total = 0.0;
        let mut i = 0;
        while let Some((u0, u1, piece)) = self.shot_piece(i, start) {
            let (a, b) = (start + u0, (start + u1).min(next_start));
            if b > a {
                total += piece.integral(a, b);
            }
            i += 1;
        }
        total
    }

    /// Every shot must deliver its impulse in floating point: a pulse much shorter
    /// than the spacing of doubles at its start time would be cut short or dropped.
    /// The last shot starts latest, where the spacing is widest.
    fn check_resolvable(&self) -> Result<(), CoreError> {
        if self.impulse == 0.0 {
            return Ok(());
        }
        for k in [0, self.rounds - 1] {
            let got = self.delivered_impulse(k);
            let rel = (got - self.impulse).abs() / self.impulse;
            // An error below 1e-290 N s is nothing to any physics (subnormal impulses
            // underflow to zero force, and that is right).
            if !(rel <= 1e-6 || (got - self.impulse).abs() <= 1e-290) {
                let start = self.shot_time(k);
                return Err(CoreError::InvalidInput(format!(
                    "the pulse of shot {} (starting at t = {start} s, duration {} s) cannot be represented in \
                     double precision: the spacing of floating-point times there is {:e} s, and the shot would \
                     deliver {got} N s instead of its impulse {} N s; lengthen `duration` or shorten the burst",
                    k + 1,
                    self.duration,
                    ulp(start),
                    self.impulse
                )));
            }
        }
        Ok(())
    }
}

/// The distance from |x| to the next larger double (s, for times).
fn ulp(x: f64) -> f64 {
    let x = x.abs();
    f64::from_bits(x.to_bits() + 1) - x
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Phase {
    StartShot,
    Piece(usize),
    Tail,
    Done,
}

/// Where a walk over a burst's segments stands (see [`Burst::segments`]): shot by
/// shot, the zero-force gap before each pulse, the pulse's pieces, and the tail to
/// t_end. It holds no reference to the burst, so a lane can own both side by side.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SegmentCursor {
    k: usize,
    phase: Phase,
    /// End of the previous shot's last piece (s).
    cursor: f64,
    /// End of the current shot's latest piece (s).
    last_end: f64,
    /// The jet half of a piece split at muzzle exit, returned next.
    pending: Option<Segment>,
}

impl Default for SegmentCursor {
    fn default() -> Self {
        SegmentCursor { k: 0, phase: Phase::StartShot, cursor: 0.0, last_end: 0.0, pending: None }
    }
}

fn clip(a: f64, b: f64, t_end: f64, piece: Piece, jet: bool, slot: usize) -> Option<Segment> {
    let b = b.min(t_end);
    (b > a).then_some(Segment { t0: a, t1: b, piece, jet, continues: false, slot })
}

impl SegmentCursor {
    /// The next segment of `burst` in [0, t_end], or None after the last.
    pub fn next(&mut self, burst: &Burst, t_end: f64) -> Option<Segment> {
        if let Some(s) = self.pending.take() {
            return Some(s);
        }
        loop {
            match self.phase {
                Phase::StartShot => {
                    let start = burst.shot_time(self.k);
                    if self.k >= burst.rounds || start >= t_end {
                        self.phase = Phase::Tail;
                        continue;
                    }
                    self.phase = Phase::Piece(0);
                    self.last_end = start;
                    if start > self.cursor {
                        if let Some(s) = clip(self.cursor, start, t_end, Piece::Zero, false, 0) {
                            return Some(s);
                        }
                    }
                }
                Phase::Piece(i) => {
                    let start = burst.shot_time(self.k);
                    let Some((u0, u1, piece)) = burst.shot_piece(i, start) else {
                        self.cursor = self.last_end;
                        self.k += 1;
                        self.phase = Phase::StartShot;
                        continue;
                    };
                    self.phase = Phase::Piece(i + 1);
                    // A pulse as long as the period ends exactly where the next shot
                    // starts, whatever the rounding of start + u1.
                    let next_start = burst.next_shot_start(self.k);
                    let end = (start + u1).min(next_start);
                    self.last_end = end;
                    if start + u0 < t_end {
                        // With a device, muzzle exit splits the piece that spans it: the
                        // device acts from there on (its forces start there).
                        let exit = start + burst.barrel_time;
                        if !burst.device.is_bare() && start + u0 < exit && exit < end {
                            let first = clip(start + u0, exit, t_end, piece, false, i + 1);
                            self.pending = if exit < t_end { clip(exit, end, t_end, piece, true, i + 1) } else { None };
                            if let Some(jet) = self.pending.as_mut() {
                                jet.continues = true;
                            }
                            if first.is_some() {
                                return first;
                            }
                            if let Some(s) = self.pending.take() {
                                return Some(s);
                            }
                            continue;
                        }
                        if let Some(s) = clip(start + u0, end, t_end, piece, u0 >= burst.barrel_time, i + 1) {
                            return Some(s);
                        }
                    }
                }
                Phase::Tail => {
                    self.phase = Phase::Done;
                    if self.cursor < t_end {
                        if let Some(s) = clip(self.cursor, t_end, t_end, Piece::Zero, false, 0) {
                            return Some(s);
                        }
                    }
                }
                Phase::Done => return None,
            }
        }
    }
}

/// Iterator over a burst's segments in [0, t_end].
#[derive(Debug, Clone)]
pub struct Segments<'a> {
    burst: &'a Burst,
    t_end: f64,
    cursor: SegmentCursor,
}

impl Iterator for Segments<'_> {
    type Item = Segment;

    fn next(&mut self) -> Option<Segment> {
        self.cursor.next(self.burst, self.t_end)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn integral(burst: &Burst, t_end: f64) -> f64 {
        // Composite Gauss-Legendre (3 points) per smooth segment: exact for the linear
        // pieces, and converged far below 1e-9 for the sine and exponential ones.
        let mut segs = Vec::new();
        burst.segments_into(t_end, &mut segs);
        let nodes = [-(0.6f64).sqrt(), 0.0, (0.6f64).sqrt()];
        let weights = [5.0 / 9.0, 8.0 / 9.0, 5.0 / 9.0];
        let mut total = 0.0;
        for s in &segs {
            let n = 200;
            let h = (s.t1 - s.t0) / n as f64;
            for i in 0..n {
                let mid = s.t0 + (i as f64 + 0.5) * h;
                for (x, w) in nodes.iter().zip(weights) {
                    total += w * 0.5 * h * s.piece.force(mid + 0.5 * h * x);
                }
            }
        }
        total
    }

    /// Every shape, the tabulated one from `t` and `f`.
    fn all_shapes(t: &[f64], f: &[f64]) -> [PulseShape; 5] {
        let (table, _, _) = Table::new(t, f).unwrap();
        [
            PulseShape::Rectangular,
            PulseShape::HalfSine,
            PulseShape::Triangular,
            PulseShape::BoreExp,
            PulseShape::Tabulated(Arc::new(table)),
        ]
    }

    #[test]
    fn every_shape_delivers_its_impulse_per_shot() {
        for shape in all_shapes(&[0.0, 1e-3, 2e-3, 5e-3], &[0.0, 10.0, 4.0, 0.0]) {
            let burst = Burst { shape: shape.clone(), rounds: 4, impulse: 7.5, ..Burst::default() };
            let total = integral(&burst, 1.0);
            assert!((total - 4.0 * 7.5).abs() < 1e-9, "{shape:?}: {total}");
        }
    }

    #[test]
    fn segments_are_contiguous_and_cover_t_end() {
        let burst = Burst { shape: PulseShape::Triangular, ..Burst::default() };
        let mut segs = Vec::new();
        burst.segments_into(0.25, &mut segs);
        assert_eq!(segs[0].t0, 0.0);
        assert_eq!(segs.last().unwrap().t1, 0.25);
        for w in segs.windows(2) {
            assert_eq!(w[0].t1, w[1].t0);
        }
        let bp = burst.breakpoints(0.25).unwrap();
        let expect = [0.0, 1.5e-3, 3e-3, 0.1, 0.1015, 0.103, 0.2, 0.2015, 0.203, 0.25];
        assert_eq!(bp.len(), expect.len());
        for (a, b) in bp.iter().zip(expect) {
            assert!((a - b).abs() < 1e-15, "{bp:?}");
        }
    }

    #[test]
    fn bore_exp_is_continuous_at_the_kink() {
        let burst = Burst { shape: PulseShape::BoreExp, ..Burst::default() };
        let mut segs = Vec::new();
        burst.segments_into(0.3, &mut segs);
        let left = segs[0].piece.force(segs[0].t1);
        let right = segs[1].piece.force(segs[1].t0);
        assert!((left - right).abs() < 1e-9 * left);
    }

    #[test]
    fn bad_bursts_are_rejected() {
        let bad = [
            Burst { rounds: 0, ..Burst::default() },
            Burst { rate_rpm: 0.0, ..Burst::default() },
            Burst { impulse: -1.0, ..Burst::default() },
            Burst { duration: 0.2, ..Burst::default() },
            Burst { duration: f64::NAN, ..Burst::default() },
            Burst { shape: PulseShape::BoreExp, barrel_time: 5e-3, ..Burst::default() },
        ];
        for b in bad {
            assert!(b.validate().is_err(), "{b:?}");
        }
        assert!(Table::new(&[0.0, 2e-3, 1e-3], &[0.0, 1.0, 0.0]).is_err());
        assert!(Table::new(&[-1e-3, 2e-3], &[0.0, 1.0]).is_err());
    }

    #[test]
    fn force_at_equals_a_search_over_all_segments() {
        // The O(log) lookup against the definition: the last segment containing t.
        for shape in all_shapes(&[1e-4, 1e-3, 2e-3, 5e-3], &[0.0, 10.0, 4.0, 0.0]) {
            let burst = Burst { shape: shape.clone(), rounds: 4, duration: 6e-3, ..Burst::default() };
            let t_end = 0.35;
            let mut segs = Vec::new();
            burst.segments_into(t_end, &mut segs);
            let mut times: Vec<f64> = burst.breakpoints(t_end).unwrap();
            times.extend((0..2000).map(|i| -0.01 + 0.37 * i as f64 / 1999.0));
            for t in times {
                let brute = segs.iter().rev().find(|s| s.t0 <= t && t <= s.t1).map_or(0.0, |s| s.piece.force(t));
                assert_eq!(burst.force_at(t, t_end), brute, "{shape:?} at t = {t}");
            }
        }
    }

    #[test]
    fn unresolvable_pulses_are_rejected_and_resolvable_ones_kept() {
        let late = Burst { rounds: 2, rate_rpm: 1e-3, duration: 1e-12, barrel_time: 0.0, ..Burst::default() };
        assert!(late.validate().unwrap_err().to_string().contains("cannot be represented"));
        let short = Burst { duration: 1e-9, barrel_time: 0.0, ..Burst::default() };
        short.validate().unwrap();
        for k in [0, short.rounds - 1] {
            assert!((short.delivered_impulse(k) - short.impulse).abs() < 1e-6 * short.impulse);
        }
    }

    #[test]
    fn breakpoints_of_an_impossible_burst_are_an_error_not_an_abort() {
        let burst =
            Burst { rounds: 1_000_000_000_000, rate_rpm: 6e5, duration: 5e-5, barrel_time: 1e-5, ..Burst::default() };
        assert!(matches!(burst.breakpoints(2e8), Err(CoreError::TooLarge(_))));
    }
}
