"""Model parameters: the paper's Table 1, in SI units with angles in radians."""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any, ClassVar, Dict, Mapping, Tuple

import numpy as np

from . import _core
from .errors import InputError, InputTypeError
from .validation import real

#: Radians per degree; the paper prints K2 and C2 per degree.
DEG = math.pi / 180.0


def _as_float(name: str, value: Any) -> float:
    """Convert a field value to float, with a message that names the field (the core
    checks its domain)."""
    return real(name, value, allow_inf=True)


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

    Raises
    ------
    shoulderfire.InputTypeError
        A field is not a real number (also a TypeError).
    shoulderfire.InputError
        A value is outside its domain: non-finite; a non-positive mass or inertia; a
        negative stiffness or damping; a length beyond +-1000 m, |theta0| > pi/2 or
        g > 1e4 m/s^2 (where the model's millimetre and milliradian motions would be
        lost in floating-point rounding); a mass matrix that is not positive definite.
    """

    MA: float = 4.5
    MB: float = 7.5
    IA: float = 0.2056
    IB: float = 0.6349
    K1: float = 2000.0
    K2: float = 0.96 / DEG
    C1: float = 300.0
    C2: float = 1.13 / DEG
    L0: float = 0.4
    delta0: float = 0.02
    X0: float = 0.205
    delta: float = 0.02
    delta_p: float = 0.02
    theta0: float = 0.0
    g: float = 9.81
    #: The validated row in FIELDS order (read-only), set by __post_init__.
    _row: np.ndarray = dataclasses.field(init=False, repr=False, compare=False)

    #: Field order of :meth:`to_array` and of an (N, P) batch matrix.
    FIELDS: ClassVar[Tuple[str, ...]] = tuple(_core.PARAM_NAMES)
    #: Units of each field, for tables and axis labels.
    UNITS: ClassVar[Dict[str, str]] = {
        "MA": "kg", "MB": "kg", "IA": "kg m^2", "IB": "kg m^2", "K1": "N/m", "K2": "N m/rad",
        "C1": "N s/m", "C2": "N m s/rad", "L0": "m", "delta0": "m", "X0": "m", "delta": "m",
        "delta_p": "m", "theta0": "rad", "g": "m/s^2",
    }

    def __post_init__(self) -> None:
        for name in self.FIELDS:
            object.__setattr__(self, name, _as_float(name, getattr(self, name)))
        row = np.array([getattr(self, name) for name in self.FIELDS], dtype=np.float64)
        row.flags.writeable = False
        _core.validate_params(row)
        object.__setattr__(self, "_row", row)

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
            raise InputTypeError(f"unknown Params field(s) {unknown}; fields are {list(cls.FIELDS)}")

    def replace(self, **kw: float) -> "Params":
        """A copy with the given fields replaced (SI units)."""
        self._check_names(kw)
        return type(self)(**{**self.as_dict(), **kw})

    def scaled(self, **factors: float) -> "Params":
        """A copy with fields multiplied by factors, e.g. ``p.scaled(K1=1.5, C2=0.5)``."""
        self._check_names(factors)
        return self.replace(**{k: getattr(self, k) * _as_float(k, f) for k, f in factors.items()})

    def as_dict(self) -> Dict[str, float]:
        """The fields as a ``{name: value}`` dict (SI units)."""
        return {name: getattr(self, name) for name in self.FIELDS}

    def to_array(self) -> np.ndarray:
        """The fields as a float64 array in :attr:`FIELDS` order (a fresh copy)."""
        return self._row.copy()

    @classmethod
    def from_array(cls, row: Any) -> "Params":
        """Inverse of :meth:`to_array`."""
        from .validation import float_array

        row = float_array("row", row, 1)
        if row.shape != (len(cls.FIELDS),):
            raise InputError(f"a parameter row needs shape ({len(cls.FIELDS)},), got {row.shape}")
        return cls(**dict(zip(cls.FIELDS, row.tolist())))
