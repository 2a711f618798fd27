"""The shooter's active aim control: presets derived from the human-operator crossover model.

The control law is MODEL.md's (docs/model.md, "The shooter's active control"): delayed,
saturated PD torques about pitch and yaw, fields of :class:`~shoulderfire.Params`
(``tau_c``, ``Kp_theta``, ``Kd_theta``, ``Tmax_theta``) and
:class:`~shoulderfire.SpatialParams` (``Kp_psi``, ``Kd_psi``, ``Tmax_psi``).

A preset is not a list of gains but a human operator: a reaction delay, the crossover
frequency at which McRuer's crossover model says a practised operator closes the loop,
and a torque limit. Its gains follow from the shooter's own passive plant
(:func:`crossover_gains`): the operator adapts to the body it steers. The presets are
**assumptions** from human-operator theory, not measurements of shooters; calibrate them
(:func:`shoulderfire.calibrate` with the control fields free) to a measured pitch record
of a long burst before trusting their numbers.
"""
from __future__ import annotations

import cmath
import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Dict, Optional, Tuple

import numpy as np

from ..util.errors import InputError, InputTypeError
from ..util.validation import did_you_mean, real

if TYPE_CHECKING:  # the parameter classes call this module (Params.with_control), not it them
    from .params import Params

__all__ = ["ControlPreset", "CONTROLS", "PITCH_FIELDS", "YAW_FIELDS", "FIELDS", "crossover_gains",
           "control_fields", "with_control", "control"]

#: The control fields of the planar model (Params) and those the spatial model adds.
PITCH_FIELDS: Tuple[str, ...] = ("tau_c", "Kp_theta", "Kd_theta", "Tmax_theta")
YAW_FIELDS: Tuple[str, ...] = ("Kp_psi", "Kd_psi", "Tmax_psi")
FIELDS: Tuple[str, ...] = PITCH_FIELDS + YAW_FIELDS


@dataclass(frozen=True)
class ControlPreset:
    """A human operator: reaction delay ``tau_c`` (s), crossover frequency ``omega_c``
    (rad/s; None for the passive shooter) and torque limit ``tmax`` (N m)."""

    name: str
    tau_c: float
    omega_c: Optional[float]
    tmax: float
    description: str


#: The presets by name. ``passive`` is the paper's shooter (no gains).
CONTROLS: Dict[str, ControlPreset] = {p.name: p for p in (
    ControlPreset("passive", 0.2, None, math.inf, "the paper's passive shooter: springs and dampers only"),
    ControlPreset("trained", 0.15, 4.0, 20.0,
                  "a practised shooter: 0.15 s reaction delay, loop closed at 4 rad/s (phase margin about 60 deg "
                  "with the paper's shooter), at most 20 N m of correction"),
    ControlPreset("novice", 0.25, 2.0, 10.0,
                  "an untrained shooter: 0.25 s reaction delay, loop closed at 2 rad/s (phase margin about 80 deg), "
                  "at most 10 N m of correction"),
)}


def _check_params(params: Any) -> None:
    if not (hasattr(params, "FIELDS") and "K2" in params.FIELDS):
        raise InputTypeError(f"`params` must be a Params or SpatialParams, got {type(params).__name__}")


def _plants(params: Any) -> Dict[str, Tuple[Any, Any, Any]]:
    """Each axis's linearised passive plant at the aim pose, J s^2 + C s + K: inertia
    (kg m^2), damping (N m s/rad), stiffness (N m/rad), with the recoil held at X0 (the
    recoil mode, sqrt(K1/MA) ~ 21 rad/s, lies far above any human crossover). ``params``
    is a Params or anything with its fields as attributes (arrays: one plant a row)."""
    p = params
    th0 = p.theta0
    s0, c0 = np.sin(th0), np.cos(th0)
    j_pitch = p.IA + p.IB + p.MA * (p.X0 ** 2 + p.delta ** 2) + p.MB * (p.L0 ** 2 + p.delta0 ** 2)
    out = {"theta": (j_pitch, p.C2, p.K2)}
    if p.MODEL == "spatial":  # MODEL.md's M_psi,psi at rest
        q: Any = p
        j_yaw = (q.IT + (q.IA + q.IB) * c0 ** 2 + q.MA * ((q.X0 * c0 - q.delta * s0) ** 2 + q.e ** 2)
                 + q.MB * ((q.L0 * c0 - q.delta0 * s0) ** 2 + q.e ** 2))
        out["psi"] = (j_yaw, q.C3, q.K3)
    return out


def crossover_gains(params: "Params", tau_c: float, omega_c: float) -> Dict[str, Dict[str, float]]:
    """The gains with which the delayed loop of each axis crosses over at ``omega_c``.

    McRuer's crossover model: near crossover a practised operator makes the open loop
    ``L(jw) = Y_p(jw) Y_c(jw)`` look like ``omega_c exp(-jw tau) / (jw)``. The passive
    plant of each axis, ``Y_c = 1 / (J s^2 + C s + K)``, is damping-dominated at the
    human's crossover (``C w`` far above ``abs(K - J w^2)`` for the paper's shooter), i.e.
    ``Y_c ~ 1/(C s)``, for which the model's operator is a pure gain (no lead):
    ``Kp = abs(K - J omega_c^2 + j C omega_c)``, ``Kd = 0``.

    Parameters
    ----------
    params : Params or SpatialParams
        The shooter whose passive plant is closed (a spatial set gives the yaw axis too).
    tau_c : float
        Reaction delay (s, > 0).
    omega_c : float
        Crossover frequency (rad/s, > 0).

    Returns
    -------
    dict
        Per axis ("theta", and "psi" for the spatial model): ``Kp`` (N m/rad), ``Kd``
        (N m s/rad) and ``phase_margin`` (rad): ``pi - arg(K - J w^2 + j C w) - w tau``
        at ``w = omega_c``, the margin the delayed loop keeps.
    """
    _check_params(params)
    tau_c = real("tau_c", tau_c, positive=True)
    omega_c = real("omega_c", omega_c, positive=True)
    out = {}
    for axis, (j, c, k) in _plants(params).items():
        plant = complex(k - j * omega_c ** 2, c * omega_c)
        out[axis] = {"Kp": abs(plant), "Kd": 0.0, "phase_margin": math.pi - cmath.phase(plant) - omega_c * tau_c}
    return out


def loop_roots_in_rhp(j: Any, c: Any, k: Any, kp: Any, kd: Any, tau: Any) -> np.ndarray:
    """How many roots of the linearised delayed loop ``J s^2 + C s + K + (Kp + Kd s)
    exp(-s tau) = 0`` lie in the right half-plane (arrays broadcast; 0: the loop is
    stable).

    The method of Cooke and van den Driessche (1986): at tau = 0 the loop is the plain
    second-order ``J s^2 + (C + Kd) s + (K + Kp)``, stable for positive coefficients. As
    tau grows, roots cross the imaginary axis only at the frequencies where the delay-free
    parts match in modulus, ``|J (jw)^2 + C jw + K| = |Kp + Kd jw|``: the positive roots u
    = w^2 of ``J^2 u^2 + (C^2 - 2 K J - Kd^2) u + K^2 - Kp^2 = 0``. At such a w a pair
    crosses at the delays ``(2 pi n - arg(-P(jw) / Q(jw))) / w`` (mod 2 pi), n = 0, 1, ..., into the
    right half-plane where that quadratic rises with u, out of it where it falls. The
    count is the pairs that crossed in, less those that crossed out, at delays below tau.
    Exact for the linear loop, and cheap enough for every row of a batch.
    """
    j, c, k, kp, kd, tau = np.broadcast_arrays(*(np.asarray(a, dtype=np.float64) for a in (j, c, k, kp, kd, tau)))
    count = np.zeros(j.shape, dtype=np.int64)
    # Gains past ~1e150 overflow the squares: those rows come out undecided (0) and are
    # left to the solver's runtime guard.
    with np.errstate(all="ignore"):
        a, b, q = j * j, c * c - 2.0 * k * j - kd * kd, k * k - kp * kp
        disc = b * b - 4.0 * a * q
        root = np.sqrt(np.where(disc >= 0.0, disc, np.nan))
        for sign in (1.0, -1.0):
            u = (-b + sign * root) / (2.0 * a)
            ok = np.isfinite(u) & (u > 0.0) & ((sign > 0) | (root > 0))  # a double root counts once
            w = np.sqrt(np.where(ok, u, 1.0))
            s = 1j * w
            theta = np.mod(-np.angle(-(j * s * s + c * s + k) / (kp + kd * s)), 2.0 * np.pi)  # exp(-jw tau) = -P/Q
            first = theta / w  # the smallest crossing delay at this frequency
            crossings = np.where(ok & (tau > first), np.floor((tau - first) * w / (2.0 * np.pi)) + 1.0, 0.0)
            rising = (2.0 * a * u + b) > 0.0
            count += (2 * np.where(rising, 1, -1) * crossings).astype(np.int64)
    return np.maximum(count, 0)


def unstable_loop(params: Any) -> np.ndarray:
    """Per row, whether the shooter's linearised delayed aim loop (either axis) has roots in
    the right half-plane (:func:`loop_roots_in_rhp` on each axis's passive plant and gains).
    ``params``: a Params, or an object with its fields as arrays and ``MODEL``."""
    out: Any = False
    axes = ("theta", "psi") if params.MODEL == "spatial" else ("theta",)
    gains = {a: (getattr(params, f"Kp_{a}"), getattr(params, f"Kd_{a}")) for a in axes}
    active = {a: (np.asarray(kp) != 0) | (np.asarray(kd) != 0) for a, (kp, kd) in gains.items()}
    if not any(np.any(v) for v in active.values()):  # a passive shooter: nothing to decide
        return np.asarray(out, dtype=bool)
    for axis, (j, c, k) in _plants(params).items():
        if np.any(active[axis]):
            kp, kd = gains[axis]
            out = out | (active[axis] & (loop_roots_in_rhp(j, c, k, kp, kd, params.tau_c) > 0))
    return np.asarray(out, dtype=bool)


def control(name: str) -> ControlPreset:
    """The preset called ``name`` (see :data:`CONTROLS`)."""
    if not isinstance(name, str):
        raise InputTypeError(f"`control` must be a preset name (str), got {type(name).__name__}")
    if name not in CONTROLS:
        raise InputError(f"unknown control preset {name!r}{did_you_mean(name, tuple(CONTROLS))}; "
                         f"presets are {list(CONTROLS)}")
    return CONTROLS[name]


def control_fields(name: str, params: "Params") -> Dict[str, float]:
    """The control fields of preset ``name`` for the shooter ``params``, SI: the gains
    from :func:`crossover_gains` on that shooter's plant; the yaw fields only for a
    :class:`~shoulderfire.SpatialParams`."""
    preset = control(name)
    _check_params(params)
    spatial = params.MODEL == "spatial"
    if preset.omega_c is None:
        fields = {"tau_c": preset.tau_c, "Kp_theta": 0.0, "Kd_theta": 0.0, "Tmax_theta": math.inf}
        if spatial:
            fields.update(Kp_psi=0.0, Kd_psi=0.0, Tmax_psi=math.inf)
        return fields
    gains = crossover_gains(params, preset.tau_c, preset.omega_c)
    fields = {"tau_c": preset.tau_c, "Kp_theta": gains["theta"]["Kp"], "Kd_theta": gains["theta"]["Kd"],
              "Tmax_theta": preset.tmax}
    if spatial:
        fields.update(Kp_psi=gains["psi"]["Kp"], Kd_psi=gains["psi"]["Kd"], Tmax_psi=preset.tmax)
    return fields


def with_control(params: "Params", name: str, **overrides: float) -> "Params":
    """``params`` with preset ``name``'s control (for that shooter's plant), then any
    control field in ``overrides`` (SI), e.g. ``with_control(p, "trained", tau_c=0.2)``
    (the same as ``p.with_control("trained", tau_c=0.2)``)."""
    _check_params(params)
    unknown = sorted(set(overrides) - set(FIELDS))
    if unknown:
        raise InputTypeError(f"{unknown} are not control fields; they are {list(FIELDS)}")
    return params.replace(**{**control_fields(name, params), **overrides})
