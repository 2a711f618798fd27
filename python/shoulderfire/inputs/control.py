"""The shooter's active aim control: presets derived from the human-operator crossover model.

The control law is MODEL.md's (docs/model.md, "The shooter's active control"): delayed,
saturated PD torques about pitch and yaw, fields of :class:`~shoulderfire.Params`
(``tau_c``, ``Kp_theta``, ``Kd_theta``, ``Tmax_theta``) and
:class:`~shoulderfire.SpatialParams` (``Kp_psi``, ``Kd_psi``, ``Tmax_psi``).

A preset is not a list of gains but a human operator: a reaction delay, the crossover
frequency at which McRuer's crossover model says a practised operator closes the loop,
and a torque limit. Its gains follow from the shooter's own passive plant
(:func:`shoulderfire.models.aim_loop.crossover_gains`): the operator adapts to the body it steers. The presets are
**assumptions** from human-operator theory, not measurements of shooters; calibrate them
(:func:`shoulderfire.calibrate` with the control fields free) to a measured pitch record
of a long burst before trusting their numbers.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Dict, Optional, Tuple

from ..models.aim_loop import check_shooter, crossover_gains
from ..util.errors import InputError, InputTypeError
from ..util.validation import did_you_mean

if TYPE_CHECKING:  # the parameter classes call this module (Params.with_control), not it them
    from .params import Params

__all__ = ["ControlPreset", "CONTROLS", "PITCH_FIELDS", "YAW_FIELDS", "FIELDS", "control_fields", "with_control",
           "control"]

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
    from :func:`~shoulderfire.models.aim_loop.crossover_gains` on that shooter's plant; the yaw fields only for a
    :class:`~shoulderfire.SpatialParams`."""
    preset = control(name)
    check_shooter(params)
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
    check_shooter(params)
    unknown = sorted(set(overrides) - set(FIELDS))
    if unknown:
        raise InputTypeError(f"{unknown} are not control fields; they are {list(FIELDS)}")
    return params.replace(**{**control_fields(name, params), **overrides})
