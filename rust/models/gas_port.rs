//! The port drive (MODEL.md "The operating group, round two"): Le Duc interior ballistics
//! along the bore, the port's pressure while the bullet is between the port and the muzzle
//! and its blowdown after muzzle exit, and the carrier's gas chamber, a pressure state p_k
//! that drives the carrier with F_c = A_k p_k (the half-sine of `carrier` is not used).
//! Time tau is measured from the shot's start (the bullet at u_0); the tube delays the
//! port's pressure by t_tube before it reaches the chamber.

use crate::error::{positive, CoreError};
use crate::method::chebyshev::Chebyshev;

/// The port drive's fields, the column order of a batch's port rows.
pub const N_PORT: usize = 16;
pub const PORT_NAMES: [&str; N_PORT] = [
    "a", "b", "u_0", "m_b", "A_bore", "L_t", "u_p", "t_tube", "tau_b", "V_0", "A_k", "kappa", "gamma", "tau_leak",
    "tau_vent", "s_vent",
];

/// The port drive (SI: m/s, m, kg, m^2, s, m^3, m^3/s).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PortDrive {
    /// Le Duc's velocity law v(u) = a u / (b + u): a (m/s), b (m), and the travel u_0 (m)
    /// at the shot's start (t(u_0) = 0; v(0) = 0 makes t singular at 0).
    pub a: f64,
    pub b: f64,
    pub u0: f64,
    /// The bullet's mass m_b (kg) and the bore's area A (m^2).
    pub m_b: f64,
    pub area: f64,
    /// Travel to the muzzle L_t (m) and to the port u_p (m), from the seated bullet.
    pub l_t: f64,
    pub u_p: f64,
    /// The tube's delay t_tube (s) and the blowdown's time constant tau_b (s).
    pub t_tube: f64,
    pub tau_b: f64,
    /// The chamber: volume V_0 (m^3) in battery, the carrier's area A_k (m^2), the inflow
    /// constant kappa (m^3/s), the gas's gamma, the leak and vent time constants (s), and
    /// the travel s_vent (m) past which the chamber vents.
    pub v0: f64,
    pub a_k: f64,
    pub kappa: f64,
    pub gamma: f64,
    pub tau_leak: f64,
    pub tau_vent: f64,
    pub s_vent: f64,
    /// The port's opening, the bullet's exit (s after the shot's start), the muzzle's
    /// pressure (Pa) and b ln u_0 + u_0 (m), computed once ([`PortDrive::from_slice`]): the
    /// right-hand side needs them.
    cached: [f64; 4],
    /// ln u (u the travel in m) against the time (s) while the port sees the bore, from the
    /// port's opening to the bullet's exit: where [`PortDrive::travel`]'s Newton iteration
    /// starts, one step from its root (none for a row that cannot be fitted).
    travel_fit: Option<Chebyshev>,
}

/// A Newton step in w = ln u this small leaves an error below the rounding of u: on
/// h(w) = b w + e^w - rhs the error after a step is h'' / (2 h') step^2 = u / (2 (b + u)) step^2
/// <= step^2 / 2 < 1e-18.
const TRAVEL_LAST_STEP: f64 = 1e-9;

/// A decay this many time constants old is below 1e-17 of its start (e^-40 = 4.2e-18):
/// the solve takes it as over (a blowdown at the port, a vented chamber).
pub const SPENT_TIME_CONSTANTS: f64 = 40.0;

/// The time (s) over which the chamber's state is scaled to a travel ([`PortDrive::state_scale`]).
pub const PK_TIME: f64 = 1e-3;

/// Where a shot's gas is, as the port sees it (fixed on a segment: its edges are breakpoints).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PortPhase {
    /// The bullet between the port and the muzzle: p(u(tau)).
    Bore,
    /// After muzzle exit: p_e exp(-(tau - t_b) / tau_b).
    Blowdown,
}

impl PortDrive {
    pub fn from_slice(row: &[f64]) -> Result<Self, CoreError> {
        crate::error::check_row("port", &PORT_NAMES, row)?;
        let v = |i: usize| row[i];
        let mut p = PortDrive {
            a: v(0),
            b: v(1),
            u0: v(2),
            m_b: v(3),
            area: v(4),
            l_t: v(5),
            u_p: v(6),
            t_tube: v(7),
            tau_b: v(8),
            v0: v(9),
            a_k: v(10),
            kappa: v(11),
            gamma: v(12),
            tau_leak: v(13),
            tau_vent: v(14),
            s_vent: v(15),
            cached: [0.0; 4],
            travel_fit: None,
        };
        p.cached = [p.time(p.u_p), p.time(p.l_t), p.pressure(p.l_t), p.b * p.u0.ln() + p.u0];
        p.travel_fit = Chebyshev::fit(p.t_open(), p.t_exit(), |tau| p.travel(tau).ln());
        Ok(p)
    }

    pub fn to_array(&self) -> [f64; N_PORT] {
        [
            self.a,
            self.b,
            self.u0,
            self.m_b,
            self.area,
            self.l_t,
            self.u_p,
            self.t_tube,
            self.tau_b,
            self.v0,
            self.a_k,
            self.kappa,
            self.gamma,
            self.tau_leak,
            self.tau_vent,
            self.s_vent,
        ]
    }

    /// Domain checks, and against the burst: its barrel time (s) and muzzle velocity (m/s)
    /// must be this solve's (one interior ballistics), and the vent inside the stroke s_max (m).
    pub fn validate(&self, barrel_time: f64, muzzle_velocity: f64, s_max: f64) -> Result<(), CoreError> {
        for (name, v) in [
            ("a", self.a),
            ("b", self.b),
            ("u_0", self.u0),
            ("m_b", self.m_b),
            ("A_bore", self.area),
            ("tau_b", self.tau_b),
            ("V_0", self.v0),
            ("A_k", self.a_k),
            ("tau_vent", self.tau_vent),
            ("s_vent", self.s_vent),
        ] {
            positive(name, v)?;
        }
        crate::error::non_negative("kappa", self.kappa)?;
        crate::error::non_negative("t_tube", self.t_tube)?;
        // An infinite leak time is a sealed chamber.
        if !(self.tau_leak > 0.0) || self.tau_leak.is_nan() {
            return Err(CoreError::value("tau_leak", self.tau_leak, "> 0 s (inf: no leak)"));
        }
        if !(self.gamma >= 1.0 && self.gamma <= 5.0 / 3.0) {
            return Err(CoreError::value("gamma", self.gamma, "in [1, 5/3] (a gas's ratio of heats)"));
        }
        if !(self.u_p > self.u0 && self.u_p < self.l_t) {
            return Err(CoreError::value("u_p", self.u_p, "in (u_0, L_t): the port lies along the bore"));
        }
        if !(self.s_vent <= s_max) {
            return Err(CoreError::value("s_vent", self.s_vent, "<= s_max: the chamber vents inside the stroke"));
        }
        let (t_b, v_e) = (self.time(self.l_t), self.velocity(self.l_t));
        let off = |x: f64, y: f64| (x - y).abs() > 1e-9 * y.abs();
        if off(barrel_time, t_b) || off(muzzle_velocity, v_e) {
            return Err(CoreError::FieldInput {
                name: "barrel_time",
                message: format!(
                    "the port drive's interior ballistics gives barrel time {t_b} s and muzzle velocity {v_e} m/s; \
                     the burst says {barrel_time} s and {muzzle_velocity} m/s: give one, not both"
                ),
            });
        }
        Ok(())
    }

    /// Bullet velocity v(u) = a u / (b + u) (m/s) at travel u (m).
    #[inline]
    pub fn velocity(&self, u: f64) -> f64 {
        self.a * u / (self.b + u)
    }

    /// Base pressure p(u) = m_b a^2 b u / (A (b + u)^3) (Pa) at travel u (m).
    #[inline]
    pub fn pressure(&self, u: f64) -> f64 {
        let bu = self.b + u;
        self.m_b * self.a * self.a * self.b * u / (self.area * bu * bu * bu)
    }

    /// Time from the shot's start to travel u (s): (b ln(u / u_0) + u - u_0) / a.
    #[inline]
    pub fn time(&self, u: f64) -> f64 {
        (self.b * (u / self.u0).ln() + u - self.u0) / self.a
    }

    /// The travel (m) at time tau >= 0 (s) after the shot's start: the root of
    /// b ln(u/u_0) + u - u_0 = a tau, by Newton's method in w = ln u, where the left side is
    /// convex and increasing. While the port sees the bore it starts from the fitted series
    /// (`travel_fit`), one step from the root; elsewhere from u_0 + a tau, to the right of
    /// the root, where it converges monotonically.
    pub fn travel(&self, tau: f64) -> f64 {
        let rhs = self.a * tau + self.cached[3];
        let mut w = match &self.travel_fit {
            Some(fit) if fit.covers(tau) => fit.at(tau),
            _ => (self.u0 + self.a * tau.max(0.0)).ln(),
        };
        for _ in 0..60 {
            let u = w.exp();
            let step = (self.b * w + u - rhs) / (self.b + u);
            if step.abs() <= TRAVEL_LAST_STEP {
                // u e^-step to rounding: step^2 / 2 < 1e-18.
                return u - u * step;
            }
            w -= step;
        }
        w.exp()
    }

    /// The port opens (s after the shot's start): the bullet passes u_p.
    pub fn t_open(&self) -> f64 {
        self.cached[0]
    }

    /// Muzzle exit t_b (s after the shot's start).
    pub fn t_exit(&self) -> f64 {
        self.cached[1]
    }

    /// The port's pressure (Pa) at tau (s) after the shot's start in `phase`.
    pub fn port_pressure(&self, phase: PortPhase, tau: f64) -> f64 {
        match phase {
            PortPhase::Bore => self.pressure(self.travel(tau)),
            PortPhase::Blowdown => self.cached[2] * (-(tau - self.t_exit()) / self.tau_b).exp(),
        }
    }

    /// The solve's state holds p_k times this (m/Pa), for a carrier of mass `m_c` (kg): the
    /// travel the chamber's force gives the carrier in [`PK_TIME`] from rest,
    /// A_k PK_TIME^2 / m_c, so that the tolerances weigh it as they weigh s (in Pa, a vented
    /// chamber's decay down to atol would take most of the steps).
    pub fn state_scale(&self, m_c: f64) -> f64 {
        self.a_k * PK_TIME * PK_TIME / m_c
    }

    /// dp_k/dt (Pa/s) of the chamber before it vents, at p_k (Pa), the carrier at (s, s_dot)
    /// (m, m/s), with the tube's end at pressure `p_g` (Pa). Once vented it decays as
    /// -p_k / tau_vent, which the solve takes in closed form (`crate::solve::cycle`).
    #[inline]
    pub fn chamber_rate(&self, p_k: f64, s: f64, sd: f64, p_g: f64) -> f64 {
        (self.kappa * p_g - self.gamma * p_k * self.a_k * sd) / (self.v0 + self.a_k * s) - p_k / self.tau_leak
    }
}

/// Le Duc's constants (a (m/s), b (m), u_0 (m)) of a cartridge from its bullet mass m_b (kg),
/// bore area A (m^2), its muzzle velocity v (m/s) after travel L (m) in its reference barrel,
/// its peak pressure p_max (Pa) and its barrel time t_b (s) there. v = a L / (b + L) and
/// p_max = 4 m_b a^2 / (27 A b) give 4 m v^2 b^2 + (8 m v^2 L - 27 A L^2 p) b + 4 m v^2 L^2
/// = 0, whose small root is b; then a = v (b + L) / L, and u_0 solves t(L) = t_b.
pub fn le_duc(m_b: f64, area: f64, v: f64, l: f64, p_max: f64, t_b: f64) -> Result<(f64, f64, f64), CoreError> {
    for (name, x) in [("m_b", m_b), ("A_bore", area), ("muzzle_velocity", v), ("travel", l), ("p_max", p_max)] {
        positive(name, x)?;
    }
    positive("barrel_time", t_b)?;
    let (qa, qb, qc) =
        (4.0 * m_b * v * v, 8.0 * m_b * v * v * l - 27.0 * area * l * l * p_max, 4.0 * m_b * v * v * l * l);
    let disc = qb * qb - 4.0 * qa * qc;
    if !(disc >= 0.0) || !(qb < 0.0) {
        return Err(CoreError::FieldInput {
            name: "p_max",
            message: format!(
                "a peak pressure of {p_max} Pa cannot give {v} m/s after {l} m of travel with a {m_b} kg bullet:                  Le Duc needs p_max >= 16 m_b v^2 / (27 A L) = {} Pa",
                16.0 * m_b * v * v / (27.0 * area * l)
            ),
        });
    }
    // The small root without cancellation: 2c / (-b + sqrt(disc)).
    let b = 2.0 * qc / (-qb + disc.sqrt());
    let a = v * (b + l) / l;
    // b ln(L / u_0) + L - u_0 = a t_b, decreasing in u_0 on (0, L): bisection in ln u_0.
    let h = |w: f64| b * (l.ln() - w) + l - w.exp() - a * t_b;
    let (mut lo, mut hi) = (l.ln() - 200.0, l.ln());
    if !(h(lo) > 0.0) {
        return Err(CoreError::value("barrel_time", t_b, "short enough for Le Duc's bullet to start moving (u_0 > 0)"));
    }
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if h(mid) > 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    Ok((a, b, (0.5 * (lo + hi)).exp()))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn m193() -> PortDrive {
        let area = std::f64::consts::PI * 0.0057f64.powi(2) / 4.0;
        PortDrive::from_slice(&[
            1141.0,
            0.0709,
            3e-5,
            3.56e-3,
            area,
            0.508 - 0.0447,
            0.3175 - 0.0447,
            0.0,
            1e-3,
            1e-6,
            1.2e-4,
            1e-7,
            1.25,
            0.01,
            1e-3,
            0.005,
        ])
        .unwrap()
    }

    #[test]
    fn travel_inverts_time() {
        let p = m193();
        for u in [p.u0, 1e-4, 1e-3, 0.05, 0.2, p.l_t] {
            let t = p.time(u);
            assert!((p.travel(t) - u).abs() <= 1e-12 * u.max(1e-3), "u {u}: {}", p.travel(t));
        }
    }

    /// The travel by bisection on the time, which is increasing in u.
    fn travel_by_bisection(p: &PortDrive, tau: f64) -> f64 {
        let (mut lo, mut hi) = (p.u0, 10.0);
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if p.time(mid) < tau {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        0.5 * (lo + hi)
    }

    #[test]
    fn travel_from_the_fit_is_the_root_wherever_the_port_is() {
        // Rifle, carbine and pistol ports, and ports so near the bolt face that the fit
        // starts far from the root and the iteration goes on.
        for u_p in [0.3175 - 0.0447, 0.1778 - 0.0447, 0.1016 - 0.0447, 1e-3, 1e-4] {
            let mut row = m193().to_array();
            row[6] = u_p;
            let p = PortDrive::from_slice(&row).unwrap();
            assert!(p.travel_fit.is_some(), "u_p {u_p}");
            for i in 0..=200 {
                let tau = p.t_open() + (p.t_exit() - p.t_open()) * i as f64 / 200.0;
                let (u, reference) = (p.travel(tau), travel_by_bisection(&p, tau));
                // The equation's terms are rounded at about eps (2 a tau); du/d(terms) = u / (b + u).
                let conditioning = 4.0 * f64::EPSILON * 2.0 * p.a * tau * u / (p.b + u);
                assert!((u - reference).abs() <= conditioning, "u_p {u_p}, tau {tau}: {u} against {reference}");
            }
        }
    }

    #[test]
    fn peak_pressure_at_half_b() {
        let p = m193();
        let peak = 4.0 * p.m_b * p.a * p.a / (27.0 * p.area * p.b);
        assert!((p.pressure(p.b / 2.0) - peak).abs() < 1e-9 * peak);
        assert!(p.pressure(p.b / 2.0 * 1.01) < peak && p.pressure(p.b / 2.0 * 0.99) < peak);
    }
}
