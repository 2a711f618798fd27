//! The operating group (MODEL.md "The operating group: a cyclic rate that emerges"): the
//! bolt carrier, bolt and buffer as one point mass m_c on the weapon's bore line at
//! p(x - s, delta), s its rearward travel from battery. Its fields and their checks, the
//! fire modes, and the equations of the weapon with the carrier free (out of battery) for
//! either model. In battery the carrier is part of the weapon: the model's own equations
//! hold and the bolt face's reaction N says when it unlocks.
//!
//! The carrier's equations are the model's plus a point-mass correction: the model
//! carries all of M_A at p(x, delta); moving m_c of it to p(x - s, delta) adds
//! m_c (J_c^T J_c - J_w^T J_w) to M and the matching velocity and gravity terms to f, with
//! J the Jacobian of each point. Written once for any model whose points follow MODEL.md's
//! p(u, v) ([`Host`]); at s = s_dot = 0 the correction vanishes term by term.

use crate::error::{non_negative, positive, CoreError};
pub use crate::models::carrier_system::WeaponPoint;
use crate::models::carrier_system::{battery_pad_accel, dot, free_accel_of, point, BodyAt, CarrierCoeffs, FullSystem};
use crate::models::dynamics::{Drive, Dynamics, MAX_DOF};
use nalgebra::SVector;

/// The operating group's fields, the column order of a batch's carrier rows.
pub const N_CARRIER: usize = 12;
pub const CARRIER_NAMES: [&str; N_CARRIER] =
    ["m_c", "k_s", "s_pre", "c_f", "s_max", "s_feed", "k_b", "c_b", "J_c", "t_port", "d_c", "t_lock"];

/// The operating group (SI: kg, N/m, m, N s/m, N s, s).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Carrier {
    /// Moving mass m_c: carrier group plus buffer (kg).
    pub m_c: f64,
    /// Action spring rate k_s (N/m) and its preload length s_pre (m): force k_s (s + s_pre).
    pub k_s: f64,
    pub s_pre: f64,
    /// Friction c_f (N s/m).
    pub c_f: f64,
    /// Travel to the buffer stop s_max (m) and the travel that feeds a round s_feed (m).
    pub s_max: f64,
    pub s_feed: f64,
    /// Buffer stop stiffness k_b (N/m) and damping c_b (N s/m).
    pub k_b: f64,
    pub c_b: f64,
    /// Gas drive impulse J_c (N s), its delay after the shot's start t_port (s) and its
    /// duration d_c (s): a half-sine on the carrier.
    pub j_c: f64,
    pub t_port: f64,
    pub d_c: f64,
    /// Lock time t_lock (s): from the return to battery to the next shot.
    pub t_lock: f64,
}

impl Default for Carrier {
    /// MODEL.md's defaults, an M16-class rifle (857 rpm emerges).
    fn default() -> Self {
        Carrier {
            m_c: 0.47,
            k_s: 400.0,
            s_pre: 0.10,
            c_f: 3.0,
            s_max: 0.085,
            s_feed: 0.072,
            k_b: 2e6,
            c_b: 900.0,
            j_c: 2.6,
            t_port: 0.8e-3,
            d_c: 2e-3,
            t_lock: 8e-3,
        }
    }
}

/// How the shots are timed (MODEL.md "Gravity, start, firing").
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum FireMode {
    /// Today's shots at the cyclic rate; the carrier stays locked.
    #[default]
    Fixed,
    /// The next shot t_lock after the carrier returns, once it has fed.
    Automatic,
    /// One shot per trigger pull, not before the return plus t_lock.
    Semi,
}

impl FireMode {
    /// Every mode and its name, the one list (the Python layer reads it from here).
    pub const ALL: [(FireMode, &'static str); 3] =
        [(FireMode::Fixed, "fixed"), (FireMode::Automatic, "automatic"), (FireMode::Semi, "semi")];

    pub fn from_name(name: &str) -> Result<Self, CoreError> {
        crate::error::choose("mode", name, &Self::ALL)
    }
}

/// When the shots come: the mode, and for `semi` the trigger pulls (s, sorted, the first 0).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Firing {
    pub mode: FireMode,
    pub pulls: Vec<f64>,
    /// End the solve once the burst is decided (MODEL.md: the default end, past the last
    /// shot's pulse plus the fixed mode's tail); false honours `t_end` as given.
    pub early_end: bool,
}

impl Firing {
    /// Checks against a burst of `rounds`: semi needs a pull per round, sorted, from 0.
    pub fn validate(&self, rounds: usize) -> Result<(), CoreError> {
        if self.mode != FireMode::Semi {
            return Ok(());
        }
        if self.pulls.len() < rounds {
            return Err(CoreError::InvalidInput(format!(
                "semi-automatic fire needs a trigger pull per round: {} pulls for {rounds} rounds",
                self.pulls.len()
            )));
        }
        if self.pulls[0] != 0.0 {
            return Err(CoreError::value("pulls", self.pulls[0], "0 for the first pull (shot 1 at t = 0)"));
        }
        if !self.pulls.windows(2).all(|w| w[1] >= w[0]) || !self.pulls.iter().all(|p| p.is_finite()) {
            return Err(CoreError::InvalidInput("the trigger pulls must be finite and sorted".into()));
        }
        Ok(())
    }
}

/// Largest buffer stiffness accepted (N/m): stiffer contacts last under a microsecond,
/// shorter than any step the tolerance could resolve within a burst.
pub const MAX_K_B: f64 = 1e9;

impl Carrier {
    pub fn from_slice(row: &[f64]) -> Result<Self, CoreError> {
        crate::error::check_row("carrier", &CARRIER_NAMES, row)?;
        Ok(Carrier {
            m_c: row[0],
            k_s: row[1],
            s_pre: row[2],
            c_f: row[3],
            s_max: row[4],
            s_feed: row[5],
            k_b: row[6],
            c_b: row[7],
            j_c: row[8],
            t_port: row[9],
            d_c: row[10],
            t_lock: row[11],
        })
    }

    pub fn to_array(&self) -> [f64; N_CARRIER] {
        [
            self.m_c,
            self.k_s,
            self.s_pre,
            self.c_f,
            self.s_max,
            self.s_feed,
            self.k_b,
            self.c_b,
            self.j_c,
            self.t_port,
            self.d_c,
            self.t_lock,
        ]
    }

    /// Domain checks on a weapon of mass `ma` (kg) aimed at `theta0` (rad) under gravity
    /// `g` (m/s^2): m_c in (0, M_A) (the mass matrix is singular at both ends), and a
    /// spring that holds the carrier in battery at rest, k_s s_pre > m_c g sin(theta0).
    pub fn validate(&self, ma: f64, theta0: f64, g: f64) -> Result<(), CoreError> {
        if !(self.m_c > 0.0 && self.m_c < ma) {
            return Err(CoreError::value("m_c", self.m_c, "in (0, MA): the carrier is part of the weapon"));
        }
        positive("k_s", self.k_s)?;
        non_negative("s_pre", self.s_pre)?;
        non_negative("c_f", self.c_f)?;
        positive("s_max", self.s_max)?;
        if !(self.s_max <= 1.0) {
            return Err(CoreError::value("s_max", self.s_max, "<= 1 m"));
        }
        if !(self.s_feed > 0.0 && self.s_feed <= self.s_max) {
            return Err(CoreError::value("s_feed", self.s_feed, "in (0, s_max]: the feed lies inside the stroke"));
        }
        positive("k_b", self.k_b)?;
        if !(self.k_b <= MAX_K_B) {
            return Err(CoreError::value("k_b", self.k_b, "<= 1e9 N/m"));
        }
        non_negative("c_b", self.c_b)?;
        non_negative("J_c", self.j_c)?;
        non_negative("t_port", self.t_port)?;
        positive("d_c", self.d_c)?;
        non_negative("t_lock", self.t_lock)?;
        for (name, v) in [("t_port", self.t_port), ("d_c", self.d_c), ("t_lock", self.t_lock)] {
            if !(v <= 1.0) {
                return Err(CoreError::value(name, v, "<= 1 s"));
            }
        }
        let hold = self.k_s * self.s_pre - self.m_c * g * theta0.sin();
        if !(hold > 0.0) {
            return Err(CoreError::FieldInput {
                name: "s_pre",
                message: format!(
                    "the carrier cannot rest in battery: k_s s_pre = {} N must exceed its weight along the bore \
                     m_c g sin(theta0) = {} N; raise k_s or s_pre",
                    self.k_s * self.s_pre,
                    self.m_c * g * theta0.sin()
                ),
            });
        }
        Ok(())
    }

    /// The gas drive on the carrier F_c (N) at u (s) after its shot's start + t_port:
    /// (pi J_c / (2 d_c)) sin(pi u / d_c) for 0 <= u < d_c, else 0.
    #[inline]
    pub fn drive(&self, u: f64) -> f64 {
        if u >= 0.0 && u < self.d_c {
            std::f64::consts::PI * self.j_c / (2.0 * self.d_c) * (std::f64::consts::PI * u / self.d_c).sin()
        } else {
            0.0
        }
    }

    /// The buffer's bracket k_b (s - s_max) + c_b s_dot (N): its force while in contact.
    #[inline]
    pub fn buffer_bracket(&self, s: f64, sd: f64) -> f64 {
        self.k_b * (s - self.s_max) + self.c_b * sd
    }
}

/// What the carrier's equations need of a model beyond its dynamics: its mass matrix and
/// the geometry and gravity of its weapon point, which follows MODEL.md's p(u, v).
pub trait Host<const N: usize>: Dynamics<N> {
    /// M(q) of the model's coordinates (the top-left DOF x DOF block).
    fn mass(&self, y: &SVector<f64, N>) -> [[f64; MAX_DOF]; MAX_DOF];
    /// The weapon: M_A (kg), delta (m), the bore's lateral offset e (m; 0 planar) and
    /// the g the model uses (m/s^2; 0 with gravity off).
    fn weapon(&self) -> WeaponPoint;
    /// The shoulder: K1 (N/m), C1 (N s/m) and X0 (m).
    fn shoulder(&self) -> (f64, f64, f64);
}

/// The model at state `y` as the carrier's equations see it, given its own dy/dt there
/// (`dy`: its generalized forces are its M times its accelerations; M does not depend on it).
pub fn body_at<M: Host<N>, const N: usize>(m: &M, y: &SVector<f64, N>, dy: &SVector<f64, N>) -> BodyAt {
    let d = M::DOF;
    let rate = |i: usize| if i < d { y[d + i] } else { 0.0 };
    BodyAt {
        mass: m.mass(y),
        accel: std::array::from_fn(|j| if j < d { dy[d + j] } else { 0.0 }),
        x: y[0],
        xd: y[d],
        // The models' own sin/cos kernel (libm's is several times slower and the same to 1 ulp).
        sc: crate::method::fastmath::sin_cos(y[1]),
        thd: y[d + 1],
        psd: rate(2),
    }
}

impl Carrier {
    /// The fields its equations of motion use.
    pub fn coeffs(&self) -> CarrierCoeffs {
        CarrierCoeffs { m_c: self.m_c, k_s: self.k_s, s_pre: self.s_pre, c_f: self.c_f }
    }
}

/// [`FullSystem::of`] for model `m` with carrier `c` at its state `y` with its own dy/dt
/// `dy`, the carrier at (s, s_dot) (m, m/s), its drive `f_c` (N) and the force on s `f_b` (N).
#[allow(clippy::too_many_arguments)]
fn system_of<M: Host<N>, const N: usize>(
    m: &M,
    c: &Carrier,
    dy: &SVector<f64, N>,
    y: &SVector<f64, N>,
    s_c: f64,
    sd_c: f64,
    f_c: f64,
    f_b: f64,
) -> FullSystem {
    FullSystem::of(M::DOF, &body_at(m, y, dy), &m.weapon(), &c.coeffs(), s_c, sd_c, f_c, f_b)
}

/// The accelerations with the carrier free: (the model's q_ddot, s_ddot), at the model's
/// state `y` and the carrier's (s, s_dot), under `drive`, the carrier drive `f_c` (N), the
/// force on s `f_b` (N: the buffer's, and the loads along the path) and a generalized
/// force on x `extra_x` (N: the shoulder pad's correction, 0 without).
#[allow(clippy::too_many_arguments)]
pub fn free_accel<M: Host<N>, const N: usize>(
    m: &M,
    c: &Carrier,
    drive: Drive,
    y: &SVector<f64, N>,
    s: f64,
    sd: f64,
    f_c: f64,
    f_b: f64,
    extra_x: f64,
) -> ([f64; MAX_DOF], f64) {
    let body = body_at(m, y, &m.rhs(drive, y));
    free_accel_of(M::DOF, &body, &m.weapon(), &c.coeffs(), s, sd, f_c, f_b, extra_x)
}

/// The model's dy/dt in battery with a generalized force `extra_x` (N) on x added to its
/// own: M^-1 e_x extra_x more acceleration (the model's mass matrix).
pub fn locked_rhs<M: Host<N>, const N: usize>(
    m: &M,
    drive: Drive,
    y: &SVector<f64, N>,
    extra_x: f64,
) -> SVector<f64, N> {
    let mut dy = m.rhs(drive, y);
    if extra_x != 0.0 {
        let d = M::DOF;
        let a = battery_pad_accel(d, &m.mass(y), extra_x);
        for i in 0..d {
            dy[d + i] += a[i];
        }
    }
    dy
}

/// The bolt face's reaction N (N) in battery (s = s_dot = 0): the push the carrier needs
/// to stay there, sum_j M_sj q_ddot_j - f_s with the model's own accelerations (with a
/// generalized force `extra_x` (N) on x); it unlocks where N falls below 0.
pub fn battery_reaction<M: Host<N>, const N: usize>(
    m: &M,
    c: &Carrier,
    drive: Drive,
    y: &SVector<f64, N>,
    f_c: f64,
    extra_x: f64,
) -> f64 {
    let d = M::DOF;
    let dy = locked_rhs(m, drive, y, extra_x);
    let sys = system_of(m, c, &dy, y, 0.0, 0.0, f_c, 0.0);
    let mut n = -sys.f[d];
    for j in 0..d {
        n += sys.m[d][j] * dy[d + j];
    }
    n
}

/// A plastic change of the moving mass at travel `s` (m): the carrier `before` at s_dot
/// `sd_before` becomes `after` (another m_c) at `sd_after` (m/s; the bolt's pick-up or its
/// stop at chambering), the generalized momenta of the other coordinates kept:
/// A' q_dot' + b' s_dot' = A q_dot + b s_dot (A: M without row and column s, b its s column).
pub fn mass_change_impact<M: Host<N>, const N: usize>(
    m: &M,
    before: &Carrier,
    after: &Carrier,
    y: &mut SVector<f64, N>,
    s: f64,
    sd_before: f64,
    sd_after: f64,
) {
    let d = M::DOF;
    let old = system_of(m, before, &SVector::zeros(), y, s, sd_before, 0.0, 0.0);
    let new = system_of(m, after, &SVector::zeros(), y, s, sd_after, 0.0, 0.0);
    let momentum = |i: usize| {
        let mut p = old.m[i][d] * sd_before - new.m[i][d] * sd_after;
        for j in 0..d {
            p += old.m[i][j] * y[d + j];
        }
        p
    };
    let q = FullSystem::body(d, |i, j| new.m[i][j], momentum).solve();
    for i in 0..d {
        y[d + i] = q[i];
    }
}

/// The plastic return to battery: the model's rates after the carrier stops from
/// s_dot = `sd` (m/s), keeping the momenta of the other coordinates:
/// q_dot' = q_dot + A^-1 b s_dot, A the model's M, b the s column of M without M_ss.
pub fn return_impact<M: Host<N>, const N: usize>(m: &M, c: &Carrier, y: &mut SVector<f64, N>, sd: f64) {
    let d = M::DOF;
    // Only M is needed: the model's rates do not enter it.
    let sys = system_of(m, c, &SVector::zeros(), y, 0.0, sd, 0.0, 0.0);
    let dq = FullSystem::body(d, |i, j| sys.m[i][j], |i| sys.m[i][d] * sd).solve();
    for i in 0..d {
        y[d + i] += dq[i];
    }
}

/// The carrier's kinetic and potential energy beyond the model's own (J), at the model's
/// state `y` and (s, s_dot), with the buffer's elastic energy while in contact (`contact`):
/// the model's T + V plus this is conserved without drive, friction, dampers or contact
/// damping (a check of the equations).
pub fn extra_energy<M: Host<N>, const N: usize>(
    m: &M,
    c: &Carrier,
    y: &SVector<f64, N>,
    s: f64,
    sd: f64,
    contact: bool,
) -> f64 {
    let d = M::DOF;
    let rate = |i: usize| if i < d { y[d + i] } else { 0.0 };
    let w = m.weapon();
    let sc = crate::method::fastmath::sin_cos(y[1]);
    let (x, xd, thd, psd) = (y[0], y[d], y[d + 1], rate(2));
    let velocity = |u: f64, ud: f64| {
        let k = point(u, ud, w.delta, w.e, sc, thd, psd);
        let mut v = [0.0; 3];
        for (i, col) in k.jac.iter().enumerate().take(d) {
            let qd = if i == 0 { ud } else { rate(i) };
            for a in 0..3 {
                v[a] += col[a] * qd;
            }
        }
        dot(&v, &v)
    };
    let height = |u: f64| u * sc.0 + w.delta * sc.1;
    let kinetic = 0.5 * c.m_c * (velocity(x - s, xd - sd) - velocity(x, xd));
    let spring = 0.5 * c.k_s * ((s + c.s_pre).powi(2) - c.s_pre.powi(2));
    let buffer = if contact && s > c.s_max { 0.5 * c.k_b * (s - c.s_max).powi(2) } else { 0.0 };
    kinetic + spring + buffer + c.m_c * w.g * (height(x - s) - height(x))
}

impl Host<{ crate::models::planar::N_PLANAR }> for crate::models::planar::Planar {
    fn mass(&self, y: &SVector<f64, { crate::models::planar::N_PLANAR }>) -> [[f64; MAX_DOF]; MAX_DOF] {
        let m = self.mass_matrix(y[0]);
        [[m[(0, 0)], m[(0, 1)], 0.0], [m[(1, 0)], m[(1, 1)], 0.0], [0.0; MAX_DOF]]
    }

    fn weapon(&self) -> WeaponPoint {
        let p = self.params();
        WeaponPoint { ma: p.ma, delta: p.delta, e: 0.0, g: self.gravity_accel() }
    }

    fn shoulder(&self) -> (f64, f64, f64) {
        let p = self.params();
        (p.k1, p.c1, p.x0)
    }
}

impl Host<{ crate::models::spatial::N_SPATIAL }> for crate::models::spatial::Spatial {
    fn mass(&self, y: &SVector<f64, { crate::models::spatial::N_SPATIAL }>) -> [[f64; MAX_DOF]; MAX_DOF] {
        let m = self.mass_matrix(y);
        std::array::from_fn(|i| std::array::from_fn(|j| m[(i, j)]))
    }

    fn weapon(&self) -> WeaponPoint {
        let p = self.params();
        WeaponPoint { ma: p.planar.ma, delta: p.planar.delta, e: p.e, g: self.gravity_accel() }
    }

    fn shoulder(&self) -> (f64, f64, f64) {
        let p = &self.params().planar;
        (p.k1, p.c1, p.x0)
    }
}
