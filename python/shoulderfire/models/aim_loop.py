"""The shooter's aim loop, linearised: each axis's passive plant at the aim pose, the
crossover gains of a human operator (McRuer's crossover model) and the stability of the
delayed loop (its right-half-plane roots).

The control law itself is MODEL.md's (docs/model.md, "The shooter's active control"),
solved in the Rust core; its presets are inputs (:mod:`shoulderfire.inputs.control`),
whose gains this module derives from the shooter's own plant.
"""
from __future__ import annotations

import cmath
import math
from typing import TYPE_CHECKING, Any, Dict, Tuple

import numpy as np

from ..util.errors import InputTypeError
from ..util.validation import real

if TYPE_CHECKING:  # the parameter classes call this module (Params.with_control), not it them
    from ..inputs.params import Params

__all__ = ["check_shooter", "crossover_gains", "loop_roots_in_rhp", "unstable_loop"]


def check_shooter(params: Any) -> None:
    """Refuse anything but a parameter set (a Params or SpatialParams)."""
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
    check_shooter(params)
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
