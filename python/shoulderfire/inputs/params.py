"""Model parameters: the paper's Table 1, in SI units with angles in radians."""
from __future__ import annotations

import contextvars
import dataclasses
import math
from dataclasses import dataclass
from typing import Any, ClassVar, Dict, Mapping, Optional, Tuple, Type

import numpy as np

from .. import _core
from ..util import plausible
from ..util.errors import InputError, InputTypeError
from ..util.validation import check_human, checked_keywords, did_you_mean, real

#: Radians per degree; the paper prints K2 and C2 per degree.
DEG = math.pi / 180.0
#: Every field's default (SI, per radian), from the core: Table 1 (K2 = 0.96 N m/deg, C2 =
#: 1.13 N m s/deg, converted) and MODEL.md's yaw assumptions. Written once, in Rust.
_DEFAULTS_SI: Dict[str, float] = dict(_core.PARAM_DEFAULTS)


def _as_float(name: str, value: Any) -> float:
    """Convert a field value to float, with a message that names the field (the core
    checks its domain)."""
    return real(name, value, allow_inf=True)


#: The fields a replace() changes, while it builds the copy (None: a new object, every field
#: checked). A context variable, so that threads and tasks do not see each other's.
_CHANGED: "contextvars.ContextVar[Optional[frozenset]]" = contextvars.ContextVar("shoulderfire_changed",
                                                                               default=None)


@checked_keywords
@dataclass(frozen=True)
class Params:
    """Parameters of the two-body man-gun model (docs/model.md, Table 1 defaults).

    Every field is SI; pitch quantities are per **radian**. Use
    :meth:`from_paper` to give K2 and C2 per degree, as the paper prints them.

    Parameters
    ----------
    MA : float
        Weapon mass M_A (kg).
    MB : float
        Equivalent arm mass M_B (kg).
    IA : float
        Weapon moment of inertia about its own centroid I_A (kg m^2).
    IB : float
        Arm moment of inertia about its own centroid I_B (kg m^2).
    K1 : float
        Shoulder recoil stiffness along the bore (N/m).
    K2 : float
        Pitch stiffness about the shoulder (N m/rad); Table 1: 0.96 N m/deg.
    C1 : float
        Shoulder recoil damping (N s/m).
    C2 : float
        Pitch damping (N m s/rad); Table 1: 1.13 N m s/deg.
    L0 : float
        Arm centroid along the bore, from the pitch centre O (m).
    delta0 : float
        Arm centroid across the bore (m).
    X0 : float
        Rest position of the weapon centroid along the bore (m).
    delta : float
        Weapon centroid across the bore (m).
    delta_p : float
        Lever arm of the gas force about O, the paper's delta' (m).
    theta0 : float
        Aim (rest) pitch angle, positive muzzle up (rad).
    g : float
        Gravitational acceleration (m/s^2).
    Lm : float
        Weapon centroid to muzzle along the bore (m): the lever arm of a muzzle device's
        normal forces and of the muzzle's own velocity in the bullet's launch (default
        0.5 m, MODEL.md's assumption for a 4.5 kg rifle with a 20-inch barrel).
    tau_c : float
        The shooter's reaction delay (s), in (0, 10]: the active aim control acts on the
        state this long ago (default 0.2 s; it matters only with a gain).
    Kp_theta, Kd_theta : float
        Gains of the delayed pitch correction T_theta = -clip(Kp_theta (theta(t - tau_c)
        - theta0) + Kd_theta theta_dot(t - tau_c), +-Tmax_theta): N m/rad and N m s/rad,
        >= 0. Both 0 (the default) is the paper's passive shooter. See
        :mod:`shoulderfire.inputs.control` for presets.
    Tmax_theta : float
        Saturation of the pitch correction (N m, > 0; inf for none, the default).

    Raises
    ------
    shoulderfire.InputTypeError
        A field is not a real number (also a TypeError).
    shoulderfire.InputError
        A value is outside its domain: non-finite; a non-positive mass or inertia; a
        negative stiffness or damping; a length beyond +-1000 m (Lm must be > 0), abs(theta0) > pi/2 or
        g > 1e4 m/s^2 (where the model's millimetre and milliradian motions would be
        lost in floating-point rounding); a mass matrix that is not positive definite.
    """

    MA: float = _DEFAULTS_SI["MA"]
    MB: float = _DEFAULTS_SI["MB"]
    IA: float = _DEFAULTS_SI["IA"]
    IB: float = _DEFAULTS_SI["IB"]
    K1: float = _DEFAULTS_SI["K1"]
    K2: float = _DEFAULTS_SI["K2"]
    C1: float = _DEFAULTS_SI["C1"]
    C2: float = _DEFAULTS_SI["C2"]
    L0: float = _DEFAULTS_SI["L0"]
    delta0: float = _DEFAULTS_SI["delta0"]
    X0: float = _DEFAULTS_SI["X0"]
    delta: float = _DEFAULTS_SI["delta"]
    delta_p: float = _DEFAULTS_SI["delta_p"]
    theta0: float = _DEFAULTS_SI["theta0"]
    g: float = _DEFAULTS_SI["g"]
    Lm: float = _DEFAULTS_SI["Lm"]
    tau_c: float = _DEFAULTS_SI["tau_c"]
    Kp_theta: float = _DEFAULTS_SI["Kp_theta"]
    Kd_theta: float = _DEFAULTS_SI["Kd_theta"]
    Tmax_theta: float = _DEFAULTS_SI["Tmax_theta"]
    #: The validated row in FIELDS order (read-only), set by __post_init__.
    _row: np.ndarray = dataclasses.field(init=False, repr=False, compare=False)

    #: The model these parameters are for (see :data:`MODELS`).
    MODEL: ClassVar[str] = "planar"
    #: The model's state components, in the order of ``y`` and of ``samples``.
    STATE: ClassVar[Tuple[str, ...]] = ("x", "theta", "xdot", "thetadot")
    #: Field order of :meth:`to_array` and of an (N, P) batch matrix.
    FIELDS: ClassVar[Tuple[str, ...]] = tuple(_core.param_names("planar"))
    #: Units of each field, for tables and axis labels.
    UNITS: ClassVar[Dict[str, str]] = {
        "MA": "kg", "MB": "kg", "IA": "kg m^2", "IB": "kg m^2", "K1": "N/m", "K2": "N m/rad",
        "C1": "N s/m", "C2": "N m s/rad", "L0": "m", "delta0": "m", "X0": "m", "delta": "m",
        "delta_p": "m", "theta0": "rad", "g": "m/s^2", "Lm": "m", "tau_c": "s", "Kp_theta": "N m/rad",
        "Kd_theta": "N m s/rad", "Tmax_theta": "N m",
    }

    #: What each field is, for option help and tables (its unit is in UNITS).
    DESCRIPTIONS: ClassVar[Dict[str, str]] = {
        "MA": "weapon mass M_A", "MB": "equivalent arm mass M_B",
        "IA": "weapon moment of inertia about its centroid I_A", "IB": "arm moment of inertia about its centroid I_B",
        "K1": "shoulder recoil stiffness along the bore", "K2": "pitch stiffness about the shoulder",
        "C1": "shoulder recoil damping", "C2": "pitch damping", "L0": "arm centroid along the bore from the pitch "
        "centre O", "delta0": "arm centroid across the bore", "X0": "rest position of the weapon centroid along the "
        "bore", "delta": "weapon centroid across the bore", "delta_p": "lever arm of the gas force about O (delta')",
        "theta0": "aim pitch angle, + muzzle up", "g": "gravitational acceleration",
        "Lm": "weapon centroid to muzzle along the bore", "tau_c": "the shooter's reaction delay",
        "Kp_theta": "proportional gain of the delayed pitch correction",
        "Kd_theta": "derivative gain of the delayed pitch correction",
        "Tmax_theta": "saturation of the pitch correction torque",
    }

    def __post_init__(self) -> None:
        for name in self.FIELDS:
            object.__setattr__(self, name, _as_float(name, getattr(self, name)))
        row = np.array([getattr(self, name) for name in self.FIELDS], dtype=np.float64)
        row.flags.writeable = False
        _core.validate_params(row, self.MODEL)
        object.__setattr__(self, "_row", row)
        changed = _CHANGED.get()  # a copy (replace): only the fields it changes are checked again
        fields = self.FIELDS if changed is None else tuple(n for n in self.FIELDS if n in changed)
        level = 5 if changed is None else 6  # the caller of the constructor, or of replace()
        check_human({n: getattr(self, n) for n in ("K2", "C2") if n in fields}, stacklevel=level)
        plausible.check({n: getattr(self, n) for n in fields}, stacklevel=level)

    @classmethod
    def from_paper(cls, **kw: float) -> "Params":
        """Build from values in the paper's units: K2 in N m/deg, C2 in N m s/deg.

        Other fields are SI as in the class. Omitted fields take Table 1 values.
        """
        for name in ("K2", "C2"):
            if name in kw:
                kw[name] = _as_float(name, kw[name]) / DEG
        cls._check_names(kw)
        return cls(**kw)

    @classmethod
    def _check_names(cls, kw: Mapping[str, Any]) -> None:
        unknown = sorted(set(kw) - set(cls.FIELDS), key=str)
        if unknown:
            hint = ("; the yaw fields belong to SpatialParams (model='spatial')"
                    if cls.MODEL == "planar" and set(unknown) & set(SpatialParams.FIELDS) else "")
            hint = hint or did_you_mean(str(unknown[0]), cls.FIELDS)
            raise InputTypeError(f"unknown {cls.__name__} field(s) {unknown}{hint}; fields are {list(cls.FIELDS)}")

    def replace(self, **kw: float) -> "Params":
        """A copy with the given fields replaced (SI units). Only the fields it changes are
        checked for plausibility again: a value warned about once is not warned about at
        every copy (the warning points at the caller's line)."""
        self._check_names(kw)
        token = _CHANGED.set(frozenset(k for k, v in kw.items() if v != getattr(self, k)))
        try:
            return type(self)(**{**self.as_dict(), **kw})
        finally:
            _CHANGED.reset(token)

    def scaled(self, **factors: float) -> "Params":
        """A copy with fields multiplied by factors, e.g. ``p.scaled(K1=1.5, C2=0.5)``."""
        self._check_names(factors)
        return self.replace(**{k: getattr(self, k) * _as_float(k, f) for k, f in factors.items()})

    def with_control(self, preset: str, **overrides: float) -> "Params":
        """A copy with the aim-control preset ``preset`` ("passive", "trained", "novice")
        derived for this shooter's plant, then any control field in ``overrides`` (SI);
        see :mod:`shoulderfire.inputs.control`."""
        from .control import with_control

        return with_control(self, preset, **overrides)

    def as_dict(self) -> Dict[str, float]:
        """The fields as a ``{name: value}`` dict (SI units)."""
        return {name: getattr(self, name) for name in self.FIELDS}

    def to_array(self) -> np.ndarray:
        """The fields as a float64 array in ``FIELDS`` order (a fresh copy)."""
        return self._row.copy()

    @classmethod
    def from_array(cls, row: Any) -> "Params":
        """Inverse of :meth:`to_array`."""
        from ..util.validation import float_array

        row = float_array("row", row, 1)
        if row.shape != (len(cls.FIELDS),):
            raise InputError(f"a parameter row needs shape ({len(cls.FIELDS)},), got {row.shape}")
        return cls(**dict(zip(cls.FIELDS, row.tolist())))


@checked_keywords
@dataclass(frozen=True)
class SpatialParams(Params):
    """Parameters of the spatial model (docs/model.md, "The spatial model"): every
    :class:`Params` field, plus the torso yaw. The yaw defaults are MODEL.md's
    assumptions (no published shooter yaw data), to be replaced by calibration.

    Parameters
    ----------
    e : float
        Lateral offset of the bore line to the right of the torso's yaw axis (m);
        negative for a left-handed shooter. With ``e = 0`` the model is the planar one.
    IT : float
        Yaw inertia of the torso about its vertical axis (kg m^2); the weapon and the
        arms add theirs through the kinematics.
    K3 : float
        Torso yaw stiffness (N m/rad).
    C3 : float
        Torso yaw damping (N m s/rad).
    psi0 : float
        Aim yaw (rad), positive muzzle to the left; abs(psi0) <= pi/2.
    Kp_psi, Kd_psi, Tmax_psi : float
        The delayed yaw correction, as the pitch one: T_psi = -clip(Kp_psi (psi(t -
        tau_c) - psi0) + Kd_psi psi_dot(t - tau_c), +-Tmax_psi), in N m/rad, N m s/rad
        and N m (defaults 0, 0, inf: passive).
    **planar
        The :class:`Params` fields (SI).
    """

    e: float = _DEFAULTS_SI["e"]
    IT: float = _DEFAULTS_SI["IT"]
    K3: float = _DEFAULTS_SI["K3"]
    C3: float = _DEFAULTS_SI["C3"]
    psi0: float = _DEFAULTS_SI["psi0"]
    Kp_psi: float = _DEFAULTS_SI["Kp_psi"]
    Kd_psi: float = _DEFAULTS_SI["Kd_psi"]
    Tmax_psi: float = _DEFAULTS_SI["Tmax_psi"]

    MODEL: ClassVar[str] = "spatial"
    STATE: ClassVar[Tuple[str, ...]] = ("x", "theta", "psi", "xdot", "thetadot", "psidot")
    FIELDS: ClassVar[Tuple[str, ...]] = tuple(_core.param_names("spatial"))
    #: The fields the spatial model adds to the planar ones.
    YAW_FIELDS: ClassVar[Tuple[str, ...]] = tuple(_core.param_names("spatial")[len(_core.PARAM_NAMES):])
    UNITS: ClassVar[Dict[str, str]] = {**Params.UNITS, "e": "m", "IT": "kg m^2", "K3": "N m/rad",
                                       "C3": "N m s/rad", "psi0": "rad", "Kp_psi": "N m/rad",
                                       "Kd_psi": "N m s/rad", "Tmax_psi": "N m"}
    DESCRIPTIONS: ClassVar[Dict[str, str]] = {
        **Params.DESCRIPTIONS, "e": "lateral offset of the bore right of the torso's yaw axis",
        "IT": "torso yaw inertia", "K3": "torso yaw stiffness", "C3": "torso yaw damping",
        "psi0": "aim yaw, + muzzle left", "Kp_psi": "proportional gain of the delayed yaw correction",
        "Kd_psi": "derivative gain of the delayed yaw correction",
        "Tmax_psi": "saturation of the yaw correction torque"}

    @classmethod
    def from_planar(cls, planar: Params, **yaw: float) -> "SpatialParams":
        """The spatial parameters of a planar set: its fields, and the yaw fields
        from ``yaw`` (SI) or their defaults."""
        if not isinstance(planar, Params):
            raise InputTypeError(f"`planar` must be a Params, got {type(planar).__name__}")
        cls._check_names(yaw)
        planar_fields = {k: getattr(planar, k) for k in Params.FIELDS}
        yaw_fields = {k: getattr(planar, k) for k in cls.YAW_FIELDS if hasattr(planar, k)}
        return cls(**{**planar_fields, **yaw_fields, **yaw})


#: The models, by name: the parameter class of each (its FIELDS are the batch columns).
MODELS: Dict[str, Type[Params]] = {"planar": Params, "spatial": SpatialParams}


_DEFAULTS: Dict[str, Params] = {}


def default_params(model: str = "planar") -> Params:
    """The model's default parameters, built once (they are immutable)."""
    if model not in _DEFAULTS:
        _DEFAULTS[model] = MODELS[model]()
    return _DEFAULTS[model]


def model_params(params: Optional[Params], model: Optional[str] = None) -> Params:
    """The parameters to solve, for ``model`` (None: the model of ``params``).

    ``params`` None gives the model's defaults; a planar :class:`Params` for the
    spatial model takes the yaw defaults (:meth:`shoulderfire.SpatialParams.from_planar`); a
    :class:`SpatialParams` for the planar model is an error (its yaw fields would
    be ignored silently).
    """
    from ..util.validation import choice

    if params is not None and not isinstance(params, Params):
        raise InputTypeError(f"`params` must be a Params or SpatialParams, got {type(params).__name__}")
    if model is None:
        return default_params("planar") if params is None else params
    model = choice("model", model, tuple(MODELS))
    if params is None:
        return default_params(model)
    if params.MODEL == model:
        return params
    if model == "spatial":
        return SpatialParams.from_planar(params)
    raise InputError("`params` is a SpatialParams but model='planar': its yaw fields would be ignored; "
                     "pass model='spatial' or a planar Params")
