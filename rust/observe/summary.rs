//! What one solve reports, the same for every model, and the result schema: every
//! output's name, unit and meaning, written once here and exported to Python, which
//! builds its result objects from it.

use crate::method::rk::{Stats, Status};
use crate::models::dynamics::MAX_DOF;
use crate::observe::loads::Loads;

/// Scalar outputs of one trajectory. On failure every physical output is NaN; the yaw
/// outputs are 0 for a model without yaw (its psi never leaves psi0).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Summary {
    /// theta(t_end) - theta0 (rad): the paper's objective.
    pub theta_end: f64,
    /// psi(t_end) - psi0 (rad).
    pub psi_end: f64,
    /// State at t_end: the model's N values, then zeros.
    pub y_end: [f64; 2 * MAX_DOF],
    /// Largest rearward recoil max(X0 - x) (m).
    pub peak_recoil: f64,
    /// Largest muzzle rise max(theta - theta0) (rad).
    pub peak_pitch: f64,
    /// The yaw farthest from the aim, signed (rad).
    pub peak_yaw: f64,
    /// The shoulder's loads: peak force (N) and its time (s), impulse (N s), energy
    /// dissipated in C1, C2 and C3 (J).
    pub loads: Loads,
    /// Elastic energy in K1, K2 (and K3) at t_end (J).
    pub energy_stored: f64,
    pub stats: Stats,
    pub status: Status,
    /// Time reached (s): t_end on success, where the solver stopped otherwise.
    pub t_reached: f64,
}

impl Default for Summary {
    fn default() -> Self {
        Summary::failed(Status::Success, 0.0, Stats::default())
    }
}

impl Summary {
    /// The report of a solve that failed with `status` at time `t` (s).
    pub fn failed(status: Status, t: f64, stats: Stats) -> Self {
        Summary {
            theta_end: f64::NAN,
            psi_end: f64::NAN,
            y_end: [f64::NAN; 2 * MAX_DOF],
            peak_recoil: f64::NAN,
            peak_pitch: f64::NAN,
            peak_yaw: f64::NAN,
            loads: Loads::nan(),
            energy_stored: f64::NAN,
            stats,
            status,
            t_reached: t,
        }
    }
}

/// Where a result column's values come from.
#[derive(Clone, Copy)]
pub enum Source {
    /// A float of the summary.
    Real(fn(&Summary) -> f64),
    /// A counter of the solve's statistics.
    Count(fn(&Stats) -> u64),
    /// The status code.
    Status,
    /// The state at t_end (the model's N values per row).
    State,
    /// A shot value ([`crate::observe::shots::shot_value_index`]): 0 and 1 the bore's vertical and
    /// horizontal angles, 2 and 3 the launch's.
    Shot(usize),
}

/// One result column: its name, SI unit, meaning, and whether only models with yaw have it.
#[derive(Clone, Copy)]
pub struct Column {
    pub name: &'static str,
    pub unit: &'static str,
    pub doc: &'static str,
    pub yaw_only: bool,
    pub source: Source,
}

const fn col(name: &'static str, unit: &'static str, doc: &'static str, source: Source) -> Column {
    Column { name, unit, doc, yaw_only: false, source }
}

const fn yaw(name: &'static str, unit: &'static str, doc: &'static str, source: Source) -> Column {
    Column { name, unit, doc, yaw_only: true, source }
}

/// Every output a solve reports, one row per solve (per trajectory of a batch).
pub const RESULTS: &[Column] = &[
    col(
        "theta_end",
        "rad",
        "theta(t_end) - theta0: the pitch at the end of the simulation",
        Source::Real(|s| s.theta_end),
    ),
    yaw("psi_end", "rad", "psi(t_end) - psi0: the yaw at the end of the simulation", Source::Real(|s| s.psi_end)),
    col("peak_recoil", "m", "largest rearward recoil max(X0 - x)", Source::Real(|s| s.peak_recoil)),
    col("peak_pitch", "rad", "largest muzzle rise max(theta - theta0)", Source::Real(|s| s.peak_pitch)),
    yaw("peak_yaw", "rad", "the yaw farthest from the aim, signed", Source::Real(|s| s.peak_yaw)),
    col(
        "peak_shoulder_force",
        "N",
        "largest force of the weapon on the shoulder, K1 (X0 - x) - C1 x_dot",
        Source::Real(|s| s.loads.peak_force),
    ),
    col("shoulder_force_time", "s", "time of the largest shoulder force", Source::Real(|s| s.loads.t_peak)),
    col("shoulder_impulse", "N s", "integral of the shoulder force over [0, t_end]", Source::Real(|s| s.loads.impulse)),
    col("dissipated_recoil", "J", "energy dissipated in C1 over [0, t_end]", Source::Real(|s| s.loads.dissipated[0])),
    col("dissipated_pitch", "J", "energy dissipated in C2 over [0, t_end]", Source::Real(|s| s.loads.dissipated[1])),
    yaw("dissipated_yaw", "J", "energy dissipated in C3 over [0, t_end]", Source::Real(|s| s.loads.dissipated[2])),
    col("energy_stored", "J", "elastic energy in the springs at t_end", Source::Real(|s| s.energy_stored)),
    col(
        "t_reached",
        "s",
        "time reached: t_end on success, where the solver stopped otherwise",
        Source::Real(|s| s.t_reached),
    ),
    col("nfev", "1", "right-hand-side evaluations", Source::Count(|s| s.nfev)),
    col("nsteps", "1", "attempted steps", Source::Count(|s| s.nsteps)),
    col("nrejected", "1", "rejected steps", Source::Count(|s| s.nrejected)),
    col(
        "nhistory",
        "1",
        "the most accepted steps the delayed aim control's history held at once (0 for a passive shooter)",
        Source::Count(|s| s.nhistory),
    ),
    col("status", "1", "outcome code (0 success)", Source::Status),
    col("y_end", "m, rad, m/s, rad/s", "state at t_end", Source::State),
    col(
        "shot_angles",
        "rad",
        "vertical angle of each shot's bore above the aim line at its muzzle exit",
        Source::Shot(0),
    ),
    yaw(
        "shot_angles_h",
        "rad",
        "horizontal angle of each shot's bore, positive to the shooter's right",
        Source::Shot(1),
    ),
    col(
        "launch_angles",
        "rad",
        "vertical angle of each bullet's launch direction (bore plus jump) above the aim line",
        Source::Shot(2),
    ),
    yaw(
        "launch_angles_h",
        "rad",
        "horizontal angle of each bullet's launch direction, positive to the shooter's right",
        Source::Shot(3),
    ),
];

/// The columns a model with `dof` coordinates reports.
pub fn columns(dof: usize) -> impl Iterator<Item = &'static Column> {
    RESULTS.iter().filter(move |c| dof > 2 || !c.yaw_only)
}
