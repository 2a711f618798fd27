//! A burst of identical shots at a cyclic rate: its fields and their checks, each shot's
//! pulse pieces in time (O(1) per piece, so a burst of any length is walked without
//! storing it), the force at any time, and the check that every shot's impulse survives
//! floating-point times. The walk over the burst's smooth segments is `segments`.

use std::f64::consts::PI;

use crate::error::{non_negative, positive, CoreError};
use crate::models::device::Device;
use crate::models::pulse::{Piece, PulseShape};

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
    /// The end time that follows a burst of `rounds` at `rate_rpm` (s): rounds x the shot
    /// period, one period past the last shot's start (the paper's 3 rounds at 600 rpm: its
    /// 0.3 s). The one definition; the Python layer's default `t_end` calls it.
    pub fn t_end_after(rounds: usize, rate_rpm: f64) -> f64 {
        rounds as f64 * 60.0 / rate_rpm
    }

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
    pub(crate) fn pieces_per_shot(&self) -> usize {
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
    pub(crate) fn shot_piece(&self, i: usize, start: f64) -> Option<(f64, f64, Piece)> {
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::models::pulse::Table;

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
    fn unresolvable_pulses_are_rejected_and_resolvable_ones_kept() {
        let late = Burst { rounds: 2, rate_rpm: 1e-3, duration: 1e-12, barrel_time: 0.0, ..Burst::default() };
        assert!(late.validate().unwrap_err().to_string().contains("cannot be represented"));
        let short = Burst { duration: 1e-9, barrel_time: 0.0, ..Burst::default() };
        short.validate().unwrap();
        for k in [0, short.rounds - 1] {
            assert!((short.delivered_impulse(k) - short.impulse).abs() < 1e-6 * short.impulse);
        }
    }
}
