"""Solving the model: one trajectory (`simulate`) or many in parallel (`simulate_batch`)."""
from __future__ import annotations

import enum
import math
from dataclasses import dataclass
from typing import Any, Dict, Mapping, Optional, Sequence, Union

import numpy as np

from . import _core, plausible
from ._repr import ShortRepr
from ._repr import shape as repr_shape
from .burst import ROW_FIELDS, Burst, default_burst
from .errors import InputError, InputTypeError
from .group import burst_group
from .outputs import get as get_output
from .outputs import impact_offsets, impact_points
from .params import MODELS, Params, SpatialParams, model_params
from .validation import check_human, choice, float_array, integer, real
from .validation import threads as check_threads

#: The gravity modes (docs/model.md, "Gravity modes"), from the core's one list.
GRAVITY_MODES = tuple(_core.GRAVITY_MODES)
#: The integrators: Dormand-Prince 5(4) (Hairer's DOPRI5) and 8(5,3) (DOP853), from the core.
METHODS = tuple(_core.METHODS)
#: The solver's defaults (rtol, atol, max_steps, gravity, method; t_end follows the burst),
#: from the core.
SOLVER_DEFAULTS: Dict[str, Any] = dict(_core.SOLVER_DEFAULTS)
#: The shooter's load outputs the engine computes (SimulationResult and BatchResult fields).
LOAD_FIELDS = ("peak_shoulder_force", "shoulder_force_time", "shoulder_impulse", "dissipated_recoil",
               "dissipated_pitch", "dissipated_yaw", "energy_stored")


def shoulder_force(k1: Any, c1: Any, x0: Any, x: Any, xdot: Any) -> np.ndarray:
    """The force of the weapon on the shoulder, K1 (X0 - x) - C1 x_dot (N; positive
    pushing the shoulder back), from the recoil coordinate x (m) and velocity (m/s)."""
    return np.asarray(k1 * (x0 - x) - c1 * xdot, dtype=np.float64)


def free_recoil(impulse: Any, ma: Any) -> tuple:
    """The weapon's free-recoil velocity J / M_A (m/s) and energy J^2 / (2 M_A) (J) of a
    shot of impulse J (N s) on a weapon of mass M_A (kg), for comparison."""
    impulse, ma = np.asarray(impulse, dtype=np.float64), np.asarray(ma, dtype=np.float64)
    v = impulse / ma
    return (float(v) if v.ndim == 0 else v), (float(0.5 * impulse * v) if v.ndim == 0 else 0.5 * impulse * v)
DEFAULT_MAX_STEPS: int = SOLVER_DEFAULTS["max_steps"]

_MESSAGES = dict(_core.status_messages())


class Status(enum.IntEnum):
    """Outcome of one solve (the ``status`` arrays hold these codes)."""

    SUCCESS = 0
    MAX_STEPS_REACHED = 1
    STEP_SIZE_UNDERFLOW = 2
    NON_FINITE_STATE = 3

    @property
    def message(self) -> str:
        return _MESSAGES[int(self)]


def default_t_end(burst: Burst, rate_rpm: Any = None) -> float:
    """The end time that follows the burst (s): rounds x the shot period 60 / rate_rpm,
    one period past the last shot's start (for per-row rates, the slowest row's). The
    paper's 3 rounds at 600 rpm give its 0.3 s. Rates that are not finite and > 0 are
    left out (the core refuses those rows, naming them)."""
    rates = np.asarray(burst.rate_rpm if rate_rpm is None else rate_rpm, dtype=np.float64)
    valid = rates[np.isfinite(rates) & (rates > 0)]
    return burst.rounds * 60.0 / float(valid.min() if valid.size else burst.rate_rpm)


def _check_options(t_end: Any, rtol: Any, atol: Any, gravity: Any, max_steps: Any, method: Any,
                   burst: Optional[Burst] = None, rate_rpm: Any = None) -> tuple:
    """Validate the solver options in Python, naming the argument (scipy's style);
    ``t_end`` None follows ``burst``."""
    if t_end is None and burst is not None:
        t_end = default_t_end(burst, rate_rpm)
    return (real("t_end", t_end, positive=True), real("rtol", rtol, positive=True),
            real("atol", atol, positive=True), choice("gravity", gravity, GRAVITY_MODES),
            integer("max_steps", max_steps), choice("method", method, METHODS))


def _t_eval_array(t_eval: Any) -> Optional[np.ndarray]:
    return None if t_eval is None else float_array("t_eval", t_eval, 1)


@dataclass(frozen=True, repr=False)
class SimulationResult(ShortRepr):
    """One trajectory, in scipy's ``OdeResult`` spirit.

    Attributes
    ----------
    t : ndarray, shape (n,)
        Times (s): every accepted step, or ``t_eval``.
    y : ndarray, shape (4, n) or (6, n)
        State rows x (m), theta (rad), x_dot (m/s), theta_dot (rad/s); for the
        spatial model x, theta, psi (rad), x_dot, theta_dot, psi_dot (rad/s).
    theta_end : float
        theta(t_end) - theta0 (rad): the pitch at the end of the *simulation*, the
        paper's objective. It is no shot's direction and depends on ``t_end``; the
        climb a shot sees is :attr:`climb_last` (and :attr:`shot_angles`). NaN if the
        solve failed.
    shot_angles : ndarray, shape (rounds,)
        Vertical angle of each shot above the aim line at its muzzle exit (rad): the
        planar model's theta - theta0.
    shot_angles_h : ndarray, shape (rounds,)
        Horizontal angle of each shot, positive to the shooter's right (rad); zeros
        for the planar model.
    psi_end, peak_yaw : float
        Spatial model: psi(t_end) - psi0 and the yaw farthest from the aim (signed,
        rad); 0 for the planar model.
    peak_recoil : float
        Largest rearward displacement max(X0 - x) (m).
    peak_pitch : float
        Largest muzzle rise max(theta - theta0) (rad).
    nfev, nsteps, nrejected : int
        Right-hand-side evaluations, attempted steps, rejected steps.
    status : Status
    message : str
    peak_shoulder_force, shoulder_force_time : float
        Largest force of the weapon on the shoulder, F_s = K1 (X0 - x) - C1 x_dot
        (N, positive pushing the shoulder back), and its time (s). See :attr:`shoulder_force`.
    shoulder_impulse : float
        Integral of F_s over [0, t_end] (N s).
    dissipated_recoil, dissipated_pitch, dissipated_yaw : float
        Energy dissipated in C1, C2 and (spatial) C3 over [0, t_end] (J).
    energy_stored : float
        Elastic energy in K1, K2 (and K3) at t_end (J).
    """

    t: np.ndarray
    y: np.ndarray
    theta_end: float
    shot_angles: np.ndarray
    peak_recoil: float
    peak_pitch: float
    nfev: int
    nsteps: int
    nrejected: int
    status: Status
    message: str
    params: Params
    burst: Burst
    #: The solve's gravity mode, end time (s) and integrator.
    gravity: str = "compensated"
    t_end: float = 0.3
    method: str = "dopri5"
    shot_angles_h: np.ndarray = None  # type: ignore[assignment]  # planar: zeros, set by __post_init__
    psi_end: float = 0.0
    peak_yaw: float = 0.0
    peak_shoulder_force: float = math.nan
    shoulder_force_time: float = math.nan
    shoulder_impulse: float = math.nan
    dissipated_recoil: float = math.nan
    dissipated_pitch: float = math.nan
    dissipated_yaw: float = 0.0
    energy_stored: float = math.nan

    def __post_init__(self) -> None:
        if self.shot_angles_h is None:  # planar: zeros (rounds values; broadcast_to costs more)
            object.__setattr__(self, "shot_angles_h", np.zeros(self.shot_angles.shape))

    @property
    def model(self) -> str:
        """The model solved: "planar" or "spatial"."""
        return self.params.MODEL

    @property
    def climb_last(self) -> float:
        """The climb at the last shot's muzzle exit (rad): its vertical shot angle, where
        that bullet leaves the aim line (see :attr:`shot_angles` for every shot)."""
        return float(self.shot_angles[-1])

    def _repr_items(self) -> list:
        items = [("status", self.status.name.lower()), ("model", self.model),
                 ("theta_end", f"{1e3 * self.theta_end:.4g} mrad"), ("peak_recoil", f"{1e3 * self.peak_recoil:.4g} mm"),
                 ("peak_shoulder_force", f"{self.peak_shoulder_force:.4g} N")]
        if self.model == "spatial":
            items.append(("psi_end", f"{1e3 * self.psi_end:.4g} mrad"))
        return items + [("rounds", str(self.burst.rounds)), ("t", repr_shape(self.t)), ("y", repr_shape(self.y))]

    @property
    def success(self) -> bool:
        return self.status == Status.SUCCESS

    @property
    def shoulder_force(self) -> np.ndarray:
        """The force of the weapon on the shoulder at each time ``t`` (N):
        F_s = K1 (X0 - x) - C1 x_dot, positive pushing the shoulder back."""
        return shoulder_force(self.params.K1, self.params.C1, self.params.X0, self.x, self.xdot)

    @property
    def energy_dissipated(self) -> float:
        """Energy dissipated in the shooter's body over [0, t_end] (J): C1, C2 (and C3)."""
        return self.dissipated_recoil + self.dissipated_pitch + self.dissipated_yaw

    @property
    def energy_absorbed(self) -> float:
        """Energy the shooter's body absorbs (J): dissipated, plus stored elastically at t_end."""
        return self.energy_dissipated + self.energy_stored

    @property
    def free_recoil_velocity(self) -> float:
        """The weapon's free-recoil velocity per shot, J / M_A (m/s): for comparison."""
        return free_recoil(self.burst.impulse, self.params.MA)[0]

    @property
    def free_recoil_energy(self) -> float:
        """The weapon's free-recoil energy per shot, J^2 / (2 M_A) (J): for comparison."""
        return free_recoil(self.burst.impulse, self.params.MA)[1]

    def loads(self) -> Dict[str, float]:
        """The shooter's load outputs, in the units their names say."""
        return {
            "peak_shoulder_force_N": self.peak_shoulder_force, "peak_time_ms": 1e3 * self.shoulder_force_time,
            "shoulder_impulse_Ns": self.shoulder_impulse, "dissipated_recoil_J": self.dissipated_recoil,
            "dissipated_pitch_J": self.dissipated_pitch, "dissipated_yaw_J": self.dissipated_yaw,
            "stored_J": self.energy_stored, "absorbed_J": self.energy_absorbed,
            "free_recoil_velocity_m_s": self.free_recoil_velocity, "free_recoil_energy_J": self.free_recoil_energy,
        }

    def shot_rows(self, range_m: float = 100.0) -> list:
        """Each shot: its muzzle exit (ms), vertical angle (mrad) and impact offset at
        ``range_m`` (m); for the spatial model also the horizontal angle and offset."""
        offsets = self.impact_offsets(range_m)
        rows = [{"shot": k + 1, "muzzle_exit_ms": 1e3 * te, "angle_mrad": 1e3 * a, "offset_m": float(o)}
                for k, (te, a, o) in enumerate(zip(self.burst.muzzle_exit_times, self.shot_angles, offsets))]
        if self.model == "spatial":
            h = impact_offsets(self.shot_angles_h, range_m)
            for row, a, o in zip(rows, self.shot_angles_h, h):
                row.update(h_angle_mrad=1e3 * a, h_offset_m=float(o))
        return rows

    def hit_probability(self, target: Any, range_m: float = 100.0) -> np.ndarray:
        """Probability (rounds,) that each shot hits ``target`` (a :class:`~shoulderfire.Target`)
        at ``range_m`` (m), the weapon's dispersion integrated analytically."""
        from .outputs import At

        at = At.of(range_m, target)
        return at.require_target("hit_probability").hit_probability(self.impact_points(at.range_m), at.range_m)

    def to_dict(self, range_m: float = 100.0, target: Any = None) -> Dict[str, Any]:
        """The headline numbers in the units their names say, the shots and the
        parameters; with ``target``, the hit probabilities."""
        offsets = self.impact_offsets(range_m)
        return {
            "status": self.status.name.lower(), "message": self.message,
            "theta_end_mrad": 1e3 * self.theta_end, "t_end_s": self.t_end,
            "climb_last_mrad": 1e3 * self.climb_last,
            "impact_last_m": float(impact_offsets(self.climb_last, range_m)),
            "offset_at_range_m": float(impact_offsets(self.theta_end, range_m)),
            "burst_spread_at_range_m": float(offsets.max() - offsets.min()),
            "peak_recoil_mm": 1e3 * self.peak_recoil, "peak_pitch_mrad": 1e3 * self.peak_pitch,
            "range_m": range_m, "shots": self.shot_rows(range_m), "nfev": self.nfev, "nsteps": self.nsteps,
            "nrejected": self.nrejected, "params": self.params.as_dict(), "model": self.model,
            "shoulder": self.loads(),
            **({"psi_end_mrad": 1e3 * self.psi_end, "peak_yaw_mrad": 1e3 * self.peak_yaw,
                "group": burst_group(self.impact_points(range_m)[None])}
               if self.model == "spatial" else {}),
            **({"hits": self._hits(target, range_m)} if target is not None else {}),
        }

    def _hits(self, target: Any, range_m: float) -> Dict[str, Any]:
        from .target import any_hit

        p = self.hit_probability(target, range_m)
        return {"target": target.as_dict(), "per_shot": p.tolist(), "expected": float(p.sum()),
                "any": float(any_hit(p))}

    def report(self, range_m: float = 100.0, target: Any = None) -> str:
        """A summary table: the burst, the headline numbers with units, each shot (and
        its hit probability on ``target``)."""
        d, b, r = self.to_dict(range_m, target), self.burst, range_m
        lines = [
            f"shoulderfire simulate: {self.model} model, {b.rounds} round{'s' if b.rounds > 1 else ''}, "
            f"{b.shape} {b.impulse:g} N s / {1e3 * b.duration:g} ms "
            f"pulses at {b.rate_rpm:g} rpm; gravity {self.gravity}; t_end {self.t_end:g} s"
            + ("" if self.method == "dopri5" else f"; {self.method}"), "",
            f"  {f'climb at the last shot (shot {b.rounds})':<34}{d['climb_last_mrad']:>10.4f} mrad "
            f"at its muzzle exit, {1e3 * b.muzzle_exit_times[-1]:.2f} ms",
            f"  {f'last shot impact at {r:g} m':<34}{d['impact_last_m']:>10.4f} m above the aim point",
            f"  {f'pitch at t_end = {self.t_end:g} s':<34}{d['theta_end_mrad']:>10.4f} mrad "
            "(theta_end: the bore after firing, no shot's direction)",
            f"  {f'burst vertical spread at {r:g} m':<34}{d['burst_spread_at_range_m']:>10.4f} m",
            f"  {'peak recoil max(X0 - x)':<34}{d['peak_recoil_mm']:>10.3f} mm",
            f"  {'peak pitch max(theta - theta0)':<34}{d['peak_pitch_mrad']:>10.4f} mrad",
        ]
        if self.model == "spatial":
            g = d["group"]
            lines += [
                f"  {'yaw at end psi_end':<34}{d['psi_end_mrad']:>10.4f} mrad (positive: muzzle to the left)",
                f"  {'peak yaw (signed)':<34}{d['peak_yaw_mrad']:>10.4f} mrad",
                f"  {f'group MPI at {r:g} m (h, v)':<34}{g['mpi_h']:>10.4f} m right, {g['mpi_v']:.4f} m up",
                f"  {'group extreme spread':<34}{g['extreme_spread']:>10.4f} m (largest distance of two impacts)",
                f"  {'group mean radius about MPI':<34}{g['mean_radius']:>10.4f} m",
            ]
        ld = d["shoulder"]
        lines += [
            f"  {'peak shoulder force F_s':<34}{ld['peak_shoulder_force_N']:>10.1f} N at {ld['peak_time_ms']:.2f} ms "
            "(F_s = K1 (X0 - x) - C1 x_dot, + pushing back)",
            f"  {'shoulder impulse (0 to t_end)':<34}{ld['shoulder_impulse_Ns']:>10.3f} N s "
            f"(the shots deliver {b.rounds * b.impulse:g} N s)",
            f"  {'energy absorbed by the body':<34}{ld['absorbed_J']:>10.3f} J = {self.energy_dissipated:.3f} J "
            f"dissipated + {ld['stored_J']:.3f} J stored at t_end",
            f"  {'free recoil per shot J/M_A':<34}{ld['free_recoil_velocity_m_s']:>10.3f} m/s, "
            f"J^2/(2 M_A) = {ld['free_recoil_energy_J']:.3f} J",
        ]
        if "hits" in d:
            lines += [f"  {'hits on the target':<34}{d['hits']['expected']:>10.4f} expected of {b.rounds}; "
                      f"P(at least one) {d['hits']['any']:.4f}",
                      f"  {'':<34}({target.describe()})"]
        lines += [
            f"  {'solver':<34}{self.nfev:>10d} evaluations, {self.nsteps} steps ({self.nrejected} rejected): "
            f"{d['status']}", "",
        ]
        if self.model == "spatial":
            lines.append(f"  {'shot':>4}  {'muzzle exit (ms)':>16}  {'up (mrad)':>10}  {'right (mrad)':>12}  "
                         f"{f'v at {r:g} m (m)':>14}  {f'h at {r:g} m (m)':>14}")
            lines += [f"  {s['shot']:>4}  {s['muzzle_exit_ms']:>16.2f}  {s['angle_mrad']:>10.4f}  "
                      f"{s['h_angle_mrad']:>12.4f}  {s['offset_m']:>14.4f}  {s['h_offset_m']:>14.4f}"
                      for s in d["shots"]]
        if "hits" in d:
            lines.append("  P(hit) per shot: " + ", ".join(f"{p:.4f}" for p in d["hits"]["per_shot"]))
        else:
            lines.append(f"  {'shot':>4}  {'muzzle exit (ms)':>16}  {'angle (mrad)':>12}  "
                         f"{f'offset at {r:g} m (m)':>20}")
            lines += [f"  {s['shot']:>4}  {s['muzzle_exit_ms']:>16.2f}  {s['angle_mrad']:>12.4f}  "
                      f"{s['offset_m']:>20.4f}" for s in d["shots"]]
        return "\n".join(lines)

    @property
    def x(self) -> np.ndarray:
        """Recoil coordinate x (m)."""
        return self.y[0]

    @property
    def theta(self) -> np.ndarray:
        """Pitch angle theta (rad)."""
        return self.y[1]

    @property
    def xdot(self) -> np.ndarray:
        """Recoil velocity x_dot (m/s); negative = rearward."""
        return self._state("xdot")

    @property
    def thetadot(self) -> np.ndarray:
        """Pitch rate theta_dot (rad/s)."""
        return self._state("thetadot")

    def _state(self, name: str) -> np.ndarray:
        """The state component ``name`` (see ``params.STATE``) over time."""
        return self.y[self.params.STATE.index(name)]

    @property
    def recoil(self) -> np.ndarray:
        """Recoil displacement x - X0 (m); negative = rearward."""
        return self.y[0] - self.params.X0

    @property
    def yaw(self) -> np.ndarray:
        """Torso yaw relative to the aim, psi - psi0 (rad; positive muzzle to the left);
        zeros for the planar model."""
        if self.model != "spatial":
            return np.zeros_like(self.t)
        return self._state("psi") - self.params.as_dict()["psi0"]

    @property
    def pitch(self) -> np.ndarray:
        """Pitch relative to the aim, theta - theta0 (rad)."""
        return self.y[1] - self.params.theta0

    def impact_offsets(self, range_m: float = 100.0) -> np.ndarray:
        """Vertical impact offset of each shot at ``range_m`` (m, finite and > 0): R tan(shot angle)."""
        return impact_offsets(self.shot_angles, range_m)

    def impact_points(self, range_m: float = 100.0) -> np.ndarray:
        """Impact points (rounds, 2) on the target face at ``range_m``: (h, v) in m, h
        positive to the shooter's right, v up (h = 0 for the planar model)."""
        return impact_points(self.shot_angles_h, self.shot_angles, range_m)

    def plot(self, axes: Any = None, **kw: Any):
        """Recoil displacement, recoil velocity and pitch against time (Figure 3), and
        the yaw for the spatial model."""
        from .plotting import plot_trajectory

        return plot_trajectory(self, axes=axes, **kw)

    def plot_track(self, range_m: float = 100.0, ax: Any = None, **kw: Any):
        """The burst's climb and drift on the target face at ``range_m`` (m)."""
        from .plotting import plot_track

        return plot_track(self, range_m, ax=ax, **kw)


def simulate(params: Optional[Params] = None, burst: Optional[Burst] = None, *, t_end: Optional[float] = None,
             t_eval: Any = None, rtol: float = SOLVER_DEFAULTS["rtol"], atol: float = SOLVER_DEFAULTS["atol"],
             gravity: str = SOLVER_DEFAULTS["gravity"], max_steps: int = DEFAULT_MAX_STEPS,
             model: Optional[str] = None, method: str = SOLVER_DEFAULTS["method"]) -> SimulationResult:
    """Simulate one burst fired from the shoulder.

    Parameters
    ----------
    params : Params or SpatialParams, optional
        Shooter and weapon parameters (SI); the model's defaults (Table 1) by default.
    burst : Burst, optional
        The shots; 3 rounds of 6 N s half-sine pulses at 600 rpm by default.
    model : {"planar", "spatial"}, optional
        The model to solve; by default the model of ``params`` (planar for a
        :class:`Params`). ``"spatial"`` adds the torso yaw (docs/model.md); a planar
        ``params`` then takes the yaw fields' defaults.
    t_end : float, optional
        End of the simulation (s); must reach the last shot's muzzle exit. By default
        it follows the burst: rounds x 60 / rate_rpm (0.3 s for the paper's 3 rounds
        at 600 rpm), one shot period past the last shot's start.
    t_eval : array_like, optional
        Sorted times in [0, t_end] (s) at which to report the state (dense output;
        the steps are not shortened). By default every accepted step is reported.
    rtol, atol : float
        Relative and absolute tolerances of the error control (> 0).
    gravity : {"compensated", "raw", "off"}
        ``compensated``: a muscle preload makes the aim a static equilibrium;
        ``raw``: the paper's potential as printed (the weapon sags); ``off``: g = 0.
    max_steps : int
        Limit on attempted steps over the whole solve.
    method : {"dopri5", "dop853"}
        The integrator: Dormand-Prince 5(4) (Hairer's DOPRI5, the default) or the
        8th-order DOP853, which needs fewer right-hand-side evaluations from about
        rtol 1e-7 down (docs/performance.md, work-precision). Both run in the same
        engine, with the same stops, dense output and bit-reproducibility.

    Returns
    -------
    SimulationResult

    Raises
    ------
    shoulderfire.InputError
        A bad option, or ``t_end`` before the last shot's muzzle exit.
    """
    params = model_params(params, model)
    burst = default_burst() if burst is None else burst
    if not isinstance(burst, Burst):
        raise InputTypeError(f"`burst` must be a Burst, got {type(burst).__name__}")
    t_end, rtol, atol, gravity, max_steps, method = _check_options(t_end, rtol, atol, gravity, max_steps, method,
                                                                   burst)
    plausible.check({"t_end": t_end}, stacklevel=3)
    plausible.check_free_recoil(burst.impulse, params.MA)
    options = _core.SolverOptions(t_end=t_end, rtol=rtol, atol=atol, max_steps=max_steps, gravity=gravity,
                                  method=method)
    out = _core.simulate_one(params._row, burst._core, options, _t_eval_array(t_eval), params.MODEL)
    status = Status(int(out["status"][0]))
    spatial = "psi_end" in out
    loads = {k: float(out[k][0]) for k in LOAD_FIELDS if k in out}  # type: ignore[literal-required]
    return SimulationResult(
        t=out["t"], y=out["y"].T, theta_end=float(out["theta_end"][0]),
        shot_angles=out["shot_angles"], peak_recoil=float(out["peak_recoil"][0]),
        peak_pitch=float(out["peak_pitch"][0]), nfev=int(out["nfev"][0]),
        nsteps=int(out["nsteps"][0]), nrejected=int(out["nrejected"][0]), status=status,
        message=out["message"], params=params, burst=burst, gravity=gravity, t_end=t_end, method=method,
        shot_angles_h=out["shot_angles_h"] if spatial else None,  # type: ignore[arg-type]
        psi_end=float(out["psi_end"][0]) if spatial else 0.0, peak_yaw=float(out["peak_yaw"][0]) if spatial else 0.0,
        **loads)


@dataclass(frozen=True, repr=False)
class BatchResult(ShortRepr):
    """Outputs of N trajectories; every array has N rows.

    Attributes
    ----------
    theta_end : ndarray (N,)
        theta(t_end) - theta0 (rad); NaN where the solve failed.
    y_end : ndarray (N, 4) or (N, 6)
        Final state x (m), theta (rad), x_dot (m/s), theta_dot (rad/s); spatial:
        x, theta, psi (rad), x_dot, theta_dot, psi_dot (rad/s).
    shot_angles : ndarray (N, rounds)
        Vertical angle of each shot above the aim at its muzzle exit (rad; planar:
        theta - theta0).
    peak_recoil : ndarray (N,)
        max(X0 - x) (m).
    peak_pitch : ndarray (N,)
        max(theta - theta0) (rad).
    nfev, nsteps, nrejected : ndarray (N,) of uint64
    status : ndarray (N,) of int8
        :class:`Status` codes.
    t_reached : ndarray (N,)
        Time reached (s): t_end on success.
    samples : ndarray (N, 4 or 6, len(t_eval)) or None
        States at ``t_eval`` when it was given: state first, then time, as
        :attr:`SimulationResult.y` (scipy's ``solve_ivp`` layout), so that
        ``batch.samples[i]`` is row i's ``y``. (A view of the core's time-major buffer.)
    t_eval : ndarray or None
    model : str
        "planar" or "spatial".
    method : str
        The integrator that solved the rows, "dopri5" or "dop853".
    shot_angles_h : ndarray (N, rounds)
        Horizontal angle of each shot, positive to the shooter's right (rad); zeros
        for the planar model.
    psi_end, peak_yaw : ndarray (N,)
        Spatial model: psi(t_end) - psi0 and the signed peak yaw (rad); zeros for
        the planar model.
    peak_shoulder_force, shoulder_force_time, shoulder_impulse : ndarray (N,)
        The shoulder's peak force F_s = K1 (X0 - x) - C1 x_dot (N, + pushing back), its
        time (s), and its integral over [0, t_end] (N s), computed in the engine.
    dissipated_recoil, dissipated_pitch, dissipated_yaw, energy_stored : ndarray (N,)
        Energy dissipated in C1, C2, C3 over [0, t_end] and stored in K1, K2 (K3) at
        t_end (J); ``dissipated_yaw`` is 0 for the planar model.
    free_recoil_velocity, free_recoil_energy : ndarray (N,)
        J / M_A (m/s) and J^2 / (2 M_A) (J) per shot, for comparison.
    params : ndarray (N, P)
        The parameter rows solved (``MODELS[model].FIELDS`` order, SI).
    """

    theta_end: np.ndarray
    y_end: np.ndarray
    shot_angles: np.ndarray
    peak_recoil: np.ndarray
    peak_pitch: np.ndarray
    nfev: np.ndarray
    nsteps: np.ndarray
    nrejected: np.ndarray
    status: np.ndarray
    t_reached: np.ndarray
    samples: Optional[np.ndarray] = None
    t_eval: Optional[np.ndarray] = None
    model: str = "planar"
    method: str = "dopri5"
    # Planar: read-only zeros, set by __post_init__.
    shot_angles_h: np.ndarray = None  # type: ignore[assignment]
    psi_end: np.ndarray = None  # type: ignore[assignment]
    peak_yaw: np.ndarray = None  # type: ignore[assignment]
    dissipated_yaw: np.ndarray = None  # type: ignore[assignment]
    peak_shoulder_force: np.ndarray = None  # type: ignore[assignment]
    shoulder_force_time: np.ndarray = None  # type: ignore[assignment]
    shoulder_impulse: np.ndarray = None  # type: ignore[assignment]
    dissipated_recoil: np.ndarray = None  # type: ignore[assignment]
    dissipated_pitch: np.ndarray = None  # type: ignore[assignment]
    energy_stored: np.ndarray = None  # type: ignore[assignment]
    free_recoil_velocity: np.ndarray = None  # type: ignore[assignment]
    free_recoil_energy: np.ndarray = None  # type: ignore[assignment]
    params: Optional[np.ndarray] = None

    def __post_init__(self) -> None:
        for name, like in (("shot_angles_h", self.shot_angles), ("psi_end", self.theta_end),
                           ("peak_yaw", self.theta_end), ("dissipated_yaw", self.theta_end)):
            if getattr(self, name) is None:  # planar: read-only zeros that take no memory
                object.__setattr__(self, name, np.broadcast_to(np.float64(0.0), like.shape))

    def __len__(self) -> int:
        return int(self.theta_end.shape[0])

    def _repr_items(self) -> list:
        ok = self.success
        n_ok = int(ok.sum())
        mean = f"{1e3 * float(self.theta_end[ok].mean()):.4g} mrad" if n_ok else "nan"
        items = [("rows", f"{len(self):,}"), ("model", self.model), ("method", self.method),
                 ("solved", f"{n_ok:,} of {len(self):,}"),
                 ("theta_end mean", mean), ("shot_angles", repr_shape(self.shot_angles)),
                 ("y_end", repr_shape(self.y_end))]
        if self.samples is not None:
            items.append(("samples", repr_shape(self.samples)))
        return items

    @property
    def success(self) -> np.ndarray:
        """Boolean mask of rows solved successfully."""
        return self.status == Status.SUCCESS

    @property
    def messages(self) -> list:
        """The status message of each row (the batch's ``message``, row by row)."""
        return [Status(int(s)).message for s in self.status]

    def impact_offsets(self, range_m: float = 100.0) -> np.ndarray:
        """Vertical impact offsets (N, rounds) at ``range_m`` (m, finite and > 0): R tan(shot angle)."""
        return impact_offsets(self.shot_angles, range_m)

    def impact_points(self, range_m: float = 100.0) -> np.ndarray:
        """Impact points (N, rounds, 2) on the target face at ``range_m``: (h, v) in m,
        h positive to the shooter's right, v up (h = 0 for the planar model)."""
        return impact_points(self.shot_angles_h, self.shot_angles, range_m)

    @property
    def energy_dissipated(self) -> np.ndarray:
        """Energy dissipated in the shooter's body over [0, t_end] (J): C1, C2 (and C3)."""
        return self.dissipated_recoil + self.dissipated_pitch + self.dissipated_yaw

    @property
    def energy_absorbed(self) -> np.ndarray:
        """Energy the shooter's body absorbs (J): dissipated, plus stored at t_end."""
        return self.energy_dissipated + self.energy_stored

    def shoulder_force(self) -> np.ndarray:
        """The shoulder force F_s = K1 (X0 - x) - C1 x_dot (N) at each time of ``t_eval``:
        shape (N, len(t_eval)); needs ``t_eval``."""
        if self.samples is None or self.params is None:
            raise InputError("the shoulder force curve needs the samples: give `t_eval`")
        fields = MODELS[self.model].FIELDS
        col = {n: self.params[:, fields.index(n), None] for n in ("K1", "C1", "X0")}
        state = MODELS[self.model].STATE
        return shoulder_force(col["K1"], col["C1"], col["X0"], self.samples[:, state.index("x")],
                              self.samples[:, state.index("xdot")])

    def to_frame(self, range_m: float = 100.0):
        """One row per trajectory as a pandas DataFrame: the scalar outputs, the final
        state, each shot's angle (rad) and impact offset at ``range_m`` (m), the status."""
        import pandas as pd

        cols = {"theta_end": self.theta_end, "peak_recoil": self.peak_recoil, "peak_pitch": self.peak_pitch}
        spatial = self.model == "spatial"
        if spatial:
            cols.update(psi_end=self.psi_end, peak_yaw=self.peak_yaw)
        cols.update({k: getattr(self, k) for k in LOAD_FIELDS if spatial or k != "dissipated_yaw"})
        cols.update(energy_absorbed=self.energy_absorbed, free_recoil_velocity=self.free_recoil_velocity,
                    free_recoil_energy=self.free_recoil_energy)
        for j, name in enumerate(MODELS[self.model].STATE):  # y(t_end)
            cols[f"{name}_final"] = self.y_end[:, j]
        offsets = self.impact_offsets(range_m)
        h = impact_offsets(self.shot_angles_h, range_m)
        for k in range(self.shot_angles.shape[1]):
            cols[f"shot{k + 1}_angle"] = self.shot_angles[:, k]
            cols[f"shot{k + 1}_offset"] = offsets[:, k]
            if spatial:
                cols[f"shot{k + 1}_h_angle"] = self.shot_angles_h[:, k]
                cols[f"shot{k + 1}_h_offset"] = h[:, k]
        cols.update(nfev=self.nfev, status=self.status, t_reached=self.t_reached)
        return pd.DataFrame(cols)

    def output(self, name: str, range_m: Any = 100.0, target: Any = None) -> np.ndarray:
        """A named per-row output (see :data:`shoulderfire.OUTPUTS`; units there), at
        target range ``range_m`` (m, or a :class:`~shoulderfire.outputs.At`) for the
        outputs measured at the target; the hit probabilities need ``target`` (a
        :class:`~shoulderfire.Target`)."""
        return get_output(name, "output")(self, range_m, target)


ParamsInput = Union[Params, Sequence[Params], Mapping[str, Any], np.ndarray]


def _batch_model(params: ParamsInput, base: Optional[Params], model: Optional[str]) -> Params:
    """The base parameters of a batch, of the class of the model solved: ``model`` if
    given, else the model of ``base``, of ``params`` (a Params or a sequence of them),
    else planar."""
    if base is not None and not isinstance(base, Params):
        raise InputTypeError(f"`base` must be a Params, got {type(base).__name__}")
    if model is None and base is None:
        first = params[0] if isinstance(params, Sequence) and not isinstance(params, (str, bytes)) \
            and len(params) > 0 else params
        if isinstance(first, SpatialParams):
            model = "spatial"
    return model_params(base, model)


def params_matrix(params: ParamsInput, base: Optional[Params] = None, model: Optional[str] = None) -> np.ndarray:
    """Normalise any accepted batch parameter input to an (N, P) float64 matrix of
    the model's fields (``type(base).FIELDS``: 15 planar, 20 spatial).

    Accepted: a ``Params`` (N = 1); a sequence of ``Params``; a mapping from field
    names to equal-length 1-D arrays (other fields from ``base``, the model's defaults
    by default); a table with named columns (a pandas DataFrame or a numpy structured
    array), read by name and holding every field; an (N, P) array with columns in
    ``FIELDS`` order. Planar ``Params`` for the spatial model take the yaw defaults.
    """
    base = _batch_model(params, base, model)
    cls = type(base)
    fields = cls.FIELDS
    if isinstance(params, Params):
        return model_params(params, cls.MODEL).to_array()[None, :]
    names = _column_names(params)
    if names is not None:
        # A named table is read by name, never by position; it must name every field
        # (a mapping is the way to vary a few and take the rest from `base`).
        cls._check_names(dict.fromkeys(names))
        missing = [f for f in fields if f not in names]
        if missing:
            raise InputError(f"`params` has named columns but lacks {missing}; give every field, or pass a "
                             "mapping such as {name: column} to take the others from `base`")
        params = {k: params[k] for k in names}
    if isinstance(params, Mapping):
        cls._check_names(params)
        cols = {k: float_array(f"params[{k!r}]", v, 1) for k, v in params.items()}
        check_human(cols, stacklevel=4)
        lengths = {k: v.shape[0] for k, v in cols.items()}
        if len(set(lengths.values())) > 1:
            raise InputError(f"the arrays in `params` need equal lengths, got {lengths}")
        n = next(iter(lengths.values()), 1)
        mat = np.tile(base.to_array(), (n, 1))
        for k, v in cols.items():
            mat[:, fields.index(k)] = v
        return mat
    if isinstance(params, Sequence) and not isinstance(params, (str, bytes)) and len(params) > 0 \
            and all(isinstance(p, Params) for p in params):
        return np.array([model_params(p, cls.MODEL).to_array() for p in params], dtype=np.float64)
    mat = float_array("params", params, 2)
    if mat.shape[1] == len(fields):
        check_human({n: mat[:, fields.index(n)] for n in ("K2", "C2")}, stacklevel=4)
    if mat.shape[1] != len(fields):
        other = [m for m, c in MODELS.items() if len(c.FIELDS) == mat.shape[1] and m != cls.MODEL]
        hint = f" (that is the {other[0]} model's column count: pass model={other[0]!r})" if other else ""
        raise InputError(f"`params` needs {len(fields)} columns for the {cls.MODEL} model, in the order "
                         f"{list(fields)}, got shape {mat.shape}{hint}")
    return mat


def _column_names(obj: Any) -> Optional[list]:
    """The column names of a named table (DataFrame, structured array), else None."""
    if isinstance(obj, np.ndarray):
        return list(obj.dtype.names) if obj.dtype.names else None
    columns = getattr(obj, "columns", None)
    if columns is not None and not isinstance(obj, Mapping) and hasattr(obj, "__getitem__"):
        return [str(c) for c in columns]
    return None


def _burst_rows(burst: Union[Burst, Sequence[Burst]], burst_values: Optional[Mapping[str, Any]],
                n: int, row_offset: int = 0) -> tuple:
    """Return (template burst, per-row (N, 4) matrix or None)."""
    if isinstance(burst, Burst):
        template, rows = burst, None
    else:
        if isinstance(burst, (str, bytes)) or not isinstance(burst, Sequence):
            raise InputTypeError(f"`burst` must be a Burst or a sequence of {n} Bursts, got {type(burst).__name__}")
        bursts = list(burst)
        if len(bursts) != n or not all(isinstance(b, Burst) for b in bursts):
            raise InputError(f"`burst` must be a Burst or a sequence of {n} Bursts (one per row)")
        template = bursts[0]
        for i, b in enumerate(bursts):
            if (b.shape, b.rounds, b.table) != (template.shape, template.rounds, template.table):
                raise InputError(
                    f"burst row {i + row_offset}: every Burst of a batch needs the same shape, rounds and table")
        rows = np.array([b.row_values() for b in bursts], dtype=np.float64).reshape(n, len(ROW_FIELDS))
    if burst_values is not None and not isinstance(burst_values, Mapping) and _column_names(burst_values) is None:
        raise InputTypeError(f"`burst_values` must be a mapping of field -> per-row values, got "
                             f"{type(burst_values).__name__}")
    if burst_values is not None and len(burst_values):
        unknown = sorted(set(map(str, burst_values)) - set(ROW_FIELDS))
        if unknown:
            raise InputError(f"`burst_values` keys {unknown} cannot vary per row; use {ROW_FIELDS}")
        if rows is None:
            rows = np.tile(template.row_values(), (n, 1))
        for k in burst_values:
            col = float_array(f"burst_values[{k!r}]", burst_values[k], 1)
            if col.shape[0] != n:
                raise InputError(f"`burst_values[{k!r}]` needs length {n}, got {col.shape[0]}")
            rows[:, ROW_FIELDS.index(k)] = col
    return template, rows


def simulate_batch(params: ParamsInput, burst: Union[Burst, Sequence[Burst], None] = None, *,
                   base: Optional[Params] = None, burst_values: Optional[Mapping[str, Any]] = None,
                   t_end: Optional[float] = None, t_eval: Any = None, rtol: float = SOLVER_DEFAULTS["rtol"],
                   atol: float = SOLVER_DEFAULTS["atol"],
                   gravity: str = SOLVER_DEFAULTS["gravity"], max_steps: int = DEFAULT_MAX_STEPS,
                   threads: Optional[int] = None, row_offset: int = 0,
                   model: Optional[str] = None, method: str = SOLVER_DEFAULTS["method"],
                   check_plausible: bool = True) -> BatchResult:
    """Simulate N trajectories in parallel in the Rust core (the GIL is released).

    Parameters
    ----------
    params : Params, sequence of Params, mapping or (N, P) array
        The N parameter sets. A mapping gives equal-length arrays for the varied
        fields, e.g. ``{"K1": k1s, "C2": c2s}``, the rest taken from ``base``. An
        array has ``len(FIELDS)`` columns in the model's ``FIELDS`` order (SI, K2
        and C2 per radian): ``Params.FIELDS`` (15), ``SpatialParams.FIELDS`` (20).
    burst : Burst or sequence of N Bursts, optional
        One burst for every row, or one per row (same shape, rounds and table).
    base : Params, optional
        Fields not given in a mapping ``params`` (Table 1 by default).
    burst_values : mapping, optional
        Per-row arrays for ``impulse`` (N s), ``duration`` (s), ``rate_rpm``
        (1/min) and ``barrel_time`` (s), overriding ``burst``'s values.
    t_end, t_eval, rtol, atol, gravity, max_steps, method
        As in :func:`simulate`; ``t_eval`` (s) returns ``samples``. ``t_end`` by
        default follows the burst (rounds x 60 / rate_rpm, the slowest row's rate).
    threads : int, optional
        Worker threads, 1 to ``shoulderfire._core.MAX_THREADS`` (4 per CPU, at least
        64); all cores (or ``RAYON_NUM_THREADS``) by default. Results do not depend on it.
    row_offset : int
        Index of the first row in error messages, for callers that solve one chunk
        of a larger design (Monte Carlo samples, say).
    model : {"planar", "spatial"}, optional
        The model; by default that of ``base``, else of ``params`` (SpatialParams:
        spatial), else planar.
    check_plausible : bool
        Warn (ParameterWarning) about rows outside the plausible ranges
        (:mod:`shoulderfire.plausible`). The analyses pass False for their internal
        batches and check their design box once instead.

    Returns
    -------
    BatchResult

    Raises
    ------
    shoulderfire.InputError
        A malformed array or a bad row; the message gives the row index and field.
    shoulderfire.InputTooLargeError
        The outputs (rows x rounds, rows x len(t_eval) x 4) cannot be allocated.
    """
    burst = default_burst() if burst is None else burst
    threads = check_threads(threads)
    row_offset = integer("row_offset", row_offset, low=0)
    model = _batch_model(params, base, model).MODEL
    mat = params_matrix(params, base, model)
    template, rows = _burst_rows(burst, burst_values, mat.shape[0], row_offset)
    rates = None if rows is None else rows[:, ROW_FIELDS.index("rate_rpm")]
    t_end, rtol, atol, gravity, max_steps, method = _check_options(t_end, rtol, atol, gravity, max_steps, method,
                                                                   template, rates)
    t_arr = _t_eval_array(t_eval)
    options = _core.SolverOptions(t_end=t_end, rtol=rtol, atol=atol, max_steps=max_steps, gravity=gravity,
                                  method=method)
    out = _core.simulate_batch(mat, template._core, rows, options, t_arr, threads, row_offset, model)
    impulse = template.impulse if rows is None else rows[:, ROW_FIELDS.index("impulse")]
    v_free, e_free = free_recoil(impulse, mat[:, MODELS[model].FIELDS.index("MA")])
    if check_plausible:  # after the core has validated every row: a bad row is an error first
        plausible.check({"t_end": t_end}, stacklevel=3)
        plausible.check({n: mat[:, j] for j, n in enumerate(MODELS[model].FIELDS)}, stacklevel=3)
        if rows is not None:
            plausible.check({n: rows[:, j] for j, n in enumerate(ROW_FIELDS)}, stacklevel=3)
        plausible.check({"free_recoil_velocity": v_free}, stacklevel=3)
    return BatchResult(theta_end=out["theta_end"], y_end=out["y_end"], shot_angles=out["shot_angles"],
                       peak_recoil=out["peak_recoil"], peak_pitch=out["peak_pitch"], nfev=out["nfev"],
                       nsteps=out["nsteps"], nrejected=out["nrejected"], status=out["status"],
                       t_reached=out["t_reached"],
                       samples=None if out.get("samples") is None else np.swapaxes(out["samples"], 1, 2),
                       t_eval=t_arr, model=model, method=method,
                       free_recoil_velocity=v_free, free_recoil_energy=e_free, params=mat,
                       **{k: out[k] for k in ("shot_angles_h", "psi_end", "peak_yaw", *LOAD_FIELDS)  # type: ignore[literal-required]
                          if k in out})
