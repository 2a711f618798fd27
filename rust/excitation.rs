//! The propellant-gas force F(t): a burst of identical shots, each a pulse scaled to
//! its impulse. The burst is cut into segments on which F is smooth, so the
//! integrator can stop exactly at every pulse start, end, kink and table knot.

use std::f64::consts::PI;

use crate::error::{non_negative, positive, CoreError};
use crate::simd::{Real, F};

/// The pulse shape of one shot (MODEL.md, "Excitation F(t)").
#[derive(Debug, Clone, PartialEq)]
pub enum PulseShape {
    Rectangular,
    HalfSine,
    Triangular,
    /// In-bore sine rise to the barrel time, then an exponential gas after-effect.
    BoreExp,
    /// A tabulated force-time curve, linearly interpolated.
    Tabulated(Table),
}

/// Shape codes shared with the Python binding.
impl PulseShape {
    pub fn code(&self) -> u8 {
        match self {
            PulseShape::Rectangular => 0,
            PulseShape::HalfSine => 1,
            PulseShape::Triangular => 2,
            PulseShape::BoreExp => 3,
            PulseShape::Tabulated(_) => 4,
        }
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
            return Err(CoreError::InvalidInput(
                "tabulated pulse: need at least 2 points".into(),
            ));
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
        let impulse: f64 = t
            .windows(2)
            .zip(force.windows(2))
            .map(|(tw, fw)| 0.5 * (fw[0] + fw[1]) * (tw[1] - tw[0]))
            .sum();
        if impulse <= 0.0 {
            return Err(CoreError::InvalidInput(
                "tabulated pulse: the curve's impulse (its integral) must be > 0".into(),
            ));
        }
        let u = t.iter().map(|&ti| ti / duration).collect();
        let f = force.iter().map(|&fi| fi * duration / impulse).collect();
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
    Sine { amp: f64, omega: f64, t0: f64 },
    /// amp * exp(-(t - t0) * rate)
    Exp { amp: f64, rate: f64, t0: f64 },
    /// f0 + slope (t - t0)
    Linear { f0: f64, slope: f64, t0: f64 },
}

impl Piece {
    /// F(t) (N), through the same unified formula the SIMD lanes use.
    #[inline(always)]
    pub fn force(&self, t: f64) -> f64 {
        self.coeffs().force(t)
    }

    /// The piece as coefficients of the one formula every piece shares.
    pub fn coeffs(&self) -> PieceCoeffs<f64> {
        let zero = PieceCoeffs { t0: 0.0, c0: 0.0, c1: 0.0, amp_s: 0.0, omega: 0.0, amp_e: 0.0, rate: 0.0 };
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
/// pieces still share their vector instructions.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PieceCoeffs<T = f64> {
    pub t0: T,
    pub c0: T,
    pub c1: T,
    pub amp_s: T,
    pub omega: T,
    pub amp_e: T,
    pub rate: T,
}

impl<T: Real> PieceCoeffs<T> {
    #[inline(always)]
    pub fn force(&self, t: T) -> T {
        let u = t - self.t0;
        // Most steps fall between pulses: skip the sine when no lane is on one.
        // (amp_s = 0 there, so the skipped term is an exact zero either way.)
        let sine = if self.amp_s.any_nonzero() { self.amp_s * (self.omega * u).sin_cos().0 } else { T::splat(0.0) };
        self.c0 + self.c1 * u + sine + T::exp_decay(self.amp_e, u, self.rate)
    }
}

impl<const L: usize> PieceCoeffs<F<L>> {
    pub fn zeros() -> Self {
        let z = F([0.0; L]);
        PieceCoeffs { t0: z, c0: z, c1: z, amp_s: z, omega: z, amp_e: z, rate: z }
    }

    pub fn set_lane(&mut self, l: usize, p: &PieceCoeffs<f64>) {
        self.t0.0[l] = p.t0;
        self.c0.0[l] = p.c0;
        self.c1.0[l] = p.c1;
        self.amp_s.0[l] = p.amp_s;
        self.omega.0[l] = p.omega;
        self.amp_e.0[l] = p.amp_e;
        self.rate.0[l] = p.rate;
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
        }
    }
}

/// A time interval [t0, t1] (s) on which F(t) is the smooth `piece`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Segment {
    pub t0: f64,
    pub t1: f64,
    pub piece: Piece,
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
}

impl Default for Burst {
    /// MODEL.md defaults: 3 rounds at 600 rpm, 6 N s half-sine pulses of 3 ms.
    fn default() -> Self {
        Burst {
            rounds: 3,
            rate_rpm: 600.0,
            impulse: 6.0,
            duration: 3e-3,
            barrel_time: 1e-3,
            shape: PulseShape::HalfSine,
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
        if self.shape == PulseShape::BoreExp
            && !(self.barrel_time > 0.0 && self.barrel_time < self.duration)
        {
            return Err(CoreError::InvalidInput(format!(
                "bore-exp pulse: `barrel_time` ({} s) must lie strictly inside (0, duration = {} s)",
                self.barrel_time, self.duration
            )));
        }
        Ok(())
    }

    /// The smooth pieces of one shot, relative to its start (u in s from shot start).
    /// Calls `emit(u0, u1, piece_at(shot_start))` for each piece.
    fn shot_pieces(&self, start: f64, emit: &mut impl FnMut(f64, f64, Piece)) {
        let (j, tau) = (self.impulse, self.duration);
        match &self.shape {
            PulseShape::Rectangular => emit(0.0, tau, Piece::Constant(j / tau)),
            PulseShape::HalfSine => emit(
                0.0,
                tau,
                Piece::Sine { amp: PI * j / (2.0 * tau), omega: PI / tau, t0: start },
            ),
            PulseShape::Triangular => {
                let peak = 2.0 * j / tau;
                let slope = peak / (0.5 * tau);
                emit(0.0, 0.5 * tau, Piece::Linear { f0: 0.0, slope, t0: start });
                emit(
                    0.5 * tau,
                    tau,
                    Piece::Linear { f0: peak, slope: -slope, t0: start + 0.5 * tau },
                );
            }
            PulseShape::BoreExp => {
                let tb = self.barrel_time;
                let b = (tau - tb) / 5.0;
                let unit = 2.0 * tb / PI + b * (1.0 - (-(tau - tb) / b).exp());
                let fg = j / unit;
                emit(0.0, tb, Piece::Sine { amp: fg, omega: PI / (2.0 * tb), t0: start });
                emit(tb, tau, Piece::Exp { amp: fg, rate: 1.0 / b, t0: start + tb });
            }
            PulseShape::Tabulated(table) => {
                let (u, f) = table.knots();
                let scale_f = j / tau;
                if u[0] > 0.0 {
                    emit(0.0, u[0] * tau, Piece::Zero);
                }
                for i in 0..u.len() - 1 {
                    let (ua, ub) = (u[i] * tau, u[i + 1] * tau);
                    let (fa, fb) = (f[i] * scale_f, f[i + 1] * scale_f);
                    emit(ua, ub, Piece::Linear { f0: fa, slope: (fb - fa) / (ub - ua), t0: start + ua });
                }
            }
        }
    }

    /// Fill `out` with contiguous smooth segments covering [0, t_end] (s).
    /// Reuses `out`'s allocation, so a batch worker allocates once.
    pub fn segments_into(&self, t_end: f64, out: &mut Vec<Segment>) {
        out.clear();
        let mut cursor = 0.0;
        let push = |a: f64, b: f64, piece: Piece, out: &mut Vec<Segment>| {
            let b = b.min(t_end);
            if b > a {
                out.push(Segment { t0: a, t1: b, piece });
            }
        };
        for k in 0..self.rounds {
            let start = self.shot_time(k);
            if start >= t_end {
                break;
            }
            if start > cursor {
                push(cursor, start, Piece::Zero, out);
            }
            // A pulse as long as the period ends exactly where the next shot starts,
            // whatever the rounding of start + u1.
            let next_start = if k + 1 < self.rounds { self.shot_time(k + 1) } else { f64::INFINITY };
            let mut last_end = start;
            self.shot_pieces(start, &mut |u0, u1, piece| {
                let end = (start + u1).min(next_start);
                if start + u0 < t_end {
                    push(start + u0, end, piece, out);
                }
                last_end = end;
            });
            cursor = last_end;
        }
        if cursor < t_end {
            push(cursor, t_end, Piece::Zero, out);
        }
    }

    /// Every breakpoint in [0, t_end]: pulse starts, ends, kinks and table knots (s).
    pub fn breakpoints(&self, t_end: f64) -> Vec<f64> {
        let mut segs = Vec::new();
        self.segments_into(t_end, &mut segs);
        let mut bp: Vec<f64> = segs.iter().map(|s| s.t0).collect();
        if let Some(last) = segs.last() {
            bp.push(last.t1);
        }
        bp
    }

    /// F(t) (N) at arbitrary times, for plotting and tests; at a discontinuity the
    /// value of the segment starting there (right limit), 0 outside [0, t_end].
    pub fn force_many(&self, t: &[f64], t_end: f64) -> Vec<f64> {
        let mut segs = Vec::new();
        self.segments_into(t_end, &mut segs);
        t.iter()
            .map(|&ti| segs.iter().rev().find(|s| s.t0 <= ti && ti <= s.t1).map_or(0.0, |s| s.piece.force(ti)))
            .collect()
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

    #[test]
    fn every_shape_delivers_its_impulse_per_shot() {
        let (table, _, _) = Table::new(&[0.0, 1e-3, 2e-3, 5e-3], &[0.0, 10.0, 4.0, 0.0]).unwrap();
        for shape in [
            PulseShape::Rectangular,
            PulseShape::HalfSine,
            PulseShape::Triangular,
            PulseShape::BoreExp,
            PulseShape::Tabulated(table),
        ] {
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
        let bp = burst.breakpoints(0.25);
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
}
