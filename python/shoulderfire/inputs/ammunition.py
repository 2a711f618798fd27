"""Shots from ammunition: a cartridge's recoil impulse and barrel time, a measured
breech-pressure curve, and a few named cartridges whose numbers cite their source.

The recoil impulse follows the momentum rule of recoil practice (SAAMI's, and
MODEL.md's): the bullet's momentum plus the powder gas leaving the muzzle at
``gas_velocity_factor`` times the muzzle velocity (1.75 for rifles),

    J = m_bullet v0 + m_charge (k v0).

The barrel time assumes constant acceleration from rest over the barrel length L:
t_b = 2 L / v0 (real pressure curves push hardest early, so the true in-bore time is
somewhat shorter). Masses are in grams, or in grains through the ``*_gr`` keywords;
velocities in m/s or ft/s through ``*_fps``; lengths in m or inches through ``*_in``.
Exactly one spelling of each must be given: units are never guessed.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Dict, Mapping, Optional, Tuple

import numpy as np

from ..util.errors import InputError
from ..util.validation import checked_keywords, choice, float_array, real

#: Unit factors to SI.
GRAM, GRAIN = 1e-3, 64.79891e-6  # kg (the grain is exactly 64.79891 mg)
FOOT, INCH = 0.3048, 0.0254  # m
#: Pressure units a CSV header may give, as factors to Pa; times in ms or s.
PRESSURE_UNITS = {"MPa": 1e6, "kPa": 1e3, "Pa": 1.0, "bar": 1e5, "psi": 6894.757293168361}
TIME_UNITS = {"ms": 1e-3, "s": 1.0}


def _one_of(what: str, values: Mapping[str, Tuple[Any, float]]) -> float:
    """The one value given among ``values`` (keyword -> (value, factor to SI)), in SI."""
    given = {k: v for k, v in values.items() if v[0] is not None}
    if len(given) != 1:
        names = " or ".join(f"`{k}`" for k in values)
        raise InputError(f"give the {what} as exactly one of {names}" +
                         (f", not {sorted(given)}" if given else ""))
    (key, (value, factor)), = given.items()
    return real(key, value, positive=True) * factor


@checked_keywords
@dataclass(frozen=True)
class Cartridge:
    """A cartridge fired from a barrel, in SI units.

    Attributes
    ----------
    bullet_mass, charge_mass : float
        Bullet and propellant charge masses (kg).
    muzzle_velocity : float
        Bullet velocity at the muzzle (m/s).
    barrel_length : float
        Bore length the bullet travels (m).
    gas_velocity_factor : float
        Powder gas velocity at the muzzle as a multiple of the muzzle velocity.
    source : str
        Where the numbers come from (empty for user-given cartridges).
    """

    bullet_mass: float
    charge_mass: float
    muzzle_velocity: float
    barrel_length: float
    gas_velocity_factor: float = 1.75
    source: str = ""

    def __post_init__(self) -> None:
        for name in ("bullet_mass", "muzzle_velocity", "barrel_length", "gas_velocity_factor"):
            object.__setattr__(self, name, real(name, getattr(self, name), positive=True))
        object.__setattr__(self, "charge_mass", real("charge_mass", self.charge_mass, low=0.0))

    @classmethod
    def of(cls, *, bullet_mass: Optional[float] = None, bullet_mass_gr: Optional[float] = None,
           muzzle_velocity: Optional[float] = None, muzzle_velocity_fps: Optional[float] = None,
           charge_mass: Optional[float] = None, charge_mass_gr: Optional[float] = None,
           barrel_length: Optional[float] = None, barrel_length_in: Optional[float] = None,
           gas_velocity_factor: float = 1.75) -> "Cartridge":
        """A cartridge from the units users give: ``bullet_mass`` (g) or
        ``bullet_mass_gr`` (grains); ``muzzle_velocity`` (m/s) or ``muzzle_velocity_fps``
        (ft/s); ``charge_mass`` (g) or ``charge_mass_gr`` (grains); ``barrel_length`` (m)
        or ``barrel_length_in`` (inches). Exactly one of each pair."""
        return cls(
            bullet_mass=_one_of("bullet mass", {"bullet_mass": (bullet_mass, GRAM),
                                                "bullet_mass_gr": (bullet_mass_gr, GRAIN)}),
            charge_mass=_one_of("charge mass", {"charge_mass": (charge_mass, GRAM),
                                                "charge_mass_gr": (charge_mass_gr, GRAIN)}),
            muzzle_velocity=_one_of("muzzle velocity", {"muzzle_velocity": (muzzle_velocity, 1.0),
                                                        "muzzle_velocity_fps": (muzzle_velocity_fps, FOOT)}),
            barrel_length=_one_of("barrel length", {"barrel_length": (barrel_length, 1.0),
                                                    "barrel_length_in": (barrel_length_in, INCH)}),
            gas_velocity_factor=gas_velocity_factor)

    @property
    def impulse(self) -> float:
        """Recoil impulse per shot by the momentum rule (N s): m_b v0 + m_c k v0."""
        return self.muzzle_velocity * (self.bullet_mass + self.gas_velocity_factor * self.charge_mass)

    @property
    def barrel_time(self) -> float:
        """In-bore time of the bullet (s): 2 L / v0 (constant acceleration from rest)."""
        return 2.0 * self.barrel_length / self.muzzle_velocity

    def free_recoil(self, weapon_mass: float) -> Tuple[float, float]:
        """Free-recoil velocity J / M (m/s) and energy J^2 / (2 M) (J) of a weapon of
        mass ``weapon_mass`` (kg)."""
        m = real("weapon_mass", weapon_mass, positive=True)
        return self.impulse / m, self.impulse ** 2 / (2.0 * m)

    def describe(self) -> str:
        """One line: the numbers with units, the impulse and barrel time, the source."""
        src = f"; source: {self.source}" if self.source else ""
        return (f"bullet {1e3 * self.bullet_mass:.3f} g at {self.muzzle_velocity:.1f} m/s, charge "
                f"{1e3 * self.charge_mass:.3f} g (gas at {self.gas_velocity_factor:g} x v0), barrel "
                f"{self.barrel_length:.3f} m: impulse {self.impulse:.3f} N s, barrel time "
                f"{1e3 * self.barrel_time:.3f} ms{src}")


#: Named cartridges. A number enters only with the public source it comes from; the
#: values below are nominal (lot and barrel change them by a few per cent).
CARTRIDGES: Dict[str, Cartridge] = {
    # 62 gr bullet, 26 gr of WC844 propellant, "about 3,000 feet per second": R. Lardner
    # (Associated Press), "A breakdown of the M855 round", The Messenger, 30 May 2008,
    # https://www.nwtntoday.com/2008/05/30/a-breakdown-of-the-m855-round/ ; the 20 in
    # barrel of the M16 it was designed for: https://loadoutroom.com/?p=33829 .
    "5.56x45-M855": Cartridge(bullet_mass=62 * GRAIN, charge_mass=26 * GRAIN, muzzle_velocity=3000 * FOOT,
                              barrel_length=20 * INCH,
                              source="AP, 'A breakdown of the M855 round' (2008): 62 gr bullet, 26 gr WC844, "
                                     "~3,000 ft/s; 20 in M16 barrel"),
}


def cartridge(name: str) -> Cartridge:
    """The named cartridge of :data:`CARTRIDGES`, or an InputError listing them."""
    return CARTRIDGES[choice("cartridge", name, tuple(CARTRIDGES))]


def pressure_force(t: Any, pressure: Any, bore_diameter: float) -> Tuple[np.ndarray, np.ndarray]:
    """A breech-pressure curve as the force on the weapon: times ``t`` (ms), pressure
    (MPa) and bore diameter (mm) -> (times in s, force F = p pi d^2 / 4 in N)."""
    t_arr = float_array("t", t, 1)
    p_arr = float_array("pressure", pressure, 1)
    if t_arr.shape != p_arr.shape or t_arr.size < 2:
        raise InputError(f"`t` and `pressure` must be 1-D of equal length >= 2, got shapes {t_arr.shape} and "
                         f"{p_arr.shape}")
    if (p_arr < 0).any():
        raise InputError("`pressure` must be >= 0 (MPa): a breech pressure above the ambient one")
    d = real("bore_diameter", bore_diameter, positive=True) * 1e-3
    return t_arr * 1e-3, p_arr * 1e6 * math.pi * d * d / 4.0
