"""The bullet's flight as the user sets it, and the errors of a burst at range.

:class:`Flight` holds the exterior-ballistics setting of MODEL.md's "The bullet's flight
to the target": the bullet (a drag table and ballistic coefficient), the sight's height
over the bore, the zero range, a constant crosswind and the atmosphere.
:class:`ErrorBudget` holds the errors a range card integrates over, :class:`Engagement`
a target at range with both. The flight is solved in :mod:`shoulderfire.models.ballistics`
(:meth:`Flight.table` asks it for the small-deviation table at some ranges).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Dict, Optional, Sequence, Tuple, Union

import numpy as np

from ..models.ballistics import FlightTable, flight_table
from ..util.errors import InputError, InputTypeError
from ..util.validation import bounded, checked_keywords, choice, float_array, real
from .ammunition import CARTRIDGES, Bullet

#: The default sight height over the bore (m): an assumption, an optic or carry-handle
#: sight on a service rifle sits 60-70 mm over the bore.
SIGHT_HEIGHT = 0.065
#: The default zero range (m): the 300 m battle-sight zero of many armies' rifles.
ZERO_RANGE = 300.0
#: How the sights are set at each range (:class:`Engagement`).
SIGHTS = ("zero", "range")
#: Farthest range a flight table is asked for (m).
MAX_FLIGHT_RANGE = 3000.0
#: The nearest zero range (m): below about 1 m the zero search of the flight solver fails
#: (at 0.5 m the drop at the zero was -130 mm, not 0); from 2 m on, with sight heights to
#: 0.3 m and muzzle velocities from 300 m/s, the drop at the zero is within about a
#: micrometre (tests/command/test_trust_round_four.py). 5 m keeps a margin; real zeros are
#: 25-300 m.
MIN_ZERO_RANGE = 5.0

def _bullet(value: Any) -> Bullet:
    if isinstance(value, Bullet):
        return value
    if isinstance(value, str):
        if value not in CARTRIDGES:
            raise InputError(f"`bullet`: unknown cartridge {value!r}; named cartridges: {tuple(CARTRIDGES)}, "
                             "or give a shoulderfire.inputs.ammunition.Bullet")
        bullet = CARTRIDGES[value].bullet
        if bullet is None:
            raise InputError(f"`bullet`: cartridge {value!r} has no ballistic data (drag table and BC)")
        return bullet
    raise InputTypeError(f"`bullet` must be a cartridge name or a Bullet, got {type(value).__name__}")


@checked_keywords
@dataclass(frozen=True)
class Flight:
    """The exterior-ballistics setting of the shots (MODEL.md, "The bullet's flight").

    Parameters
    ----------
    bullet : str or Bullet
        A named cartridge of :data:`shoulderfire.inputs.ammunition.CARTRIDGES` (its bullet's
        drag table and BC) or a :class:`~shoulderfire.inputs.ammunition.Bullet`. Default the
        5.56x45 M855's (G7 0.151).
    sight_height : float
        Height of the sight line over the bore axis at the muzzle (m, 0 to 0.3;
        default 0.065, an assumption).
    zero_range : float
        Range at which the nominal shot (aim pose, no motion, nominal muzzle velocity,
        still air) crosses the point of aim (m, MIN_ZERO_RANGE = 5 to 3000; default 300).
    crosswind : float
        Mean crosswind (m/s, within +-40), positive blowing from the shooter's left to
        right (it drifts the bullets right). The zero is taken in still air.
    temperature : float
        Air temperature (deg C, -60 to 60; default 15, ICAO standard).
    altitude : float
        Altitude of the range above sea level (m, -500 to 6000; default 0).
    pressure : float, optional
        Station pressure (hPa, 300 to 1100); by default the standard pressure at
        ``altitude`` (1013.25 hPa at sea level).
    """

    bullet: Union[str, Bullet] = "5.56x45-M855"
    sight_height: float = SIGHT_HEIGHT
    zero_range: float = ZERO_RANGE
    crosswind: float = 0.0
    temperature: float = 15.0
    altitude: float = 0.0
    pressure: Optional[float] = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "bullet", _bullet(self.bullet))
        object.__setattr__(self, "sight_height", bounded("sight_height", self.sight_height, 0.0, 0.3, "m"))
        object.__setattr__(self, "zero_range", bounded("zero_range", self.zero_range, MIN_ZERO_RANGE,
                                                       MAX_FLIGHT_RANGE, "m"))
        object.__setattr__(self, "crosswind", bounded("crosswind", self.crosswind, -40.0, 40.0, "m/s"))
        object.__setattr__(self, "temperature", bounded("temperature", self.temperature, -60.0, 60.0, "deg C"))
        object.__setattr__(self, "altitude", bounded("altitude", self.altitude, -500.0, 6000.0, "m"))
        if self.pressure is not None:
            object.__setattr__(self, "pressure", bounded("pressure", self.pressure, 300.0, 1100.0, "hPa"))

    def describe(self) -> str:
        """One line: the bullet, the sight, the zero, the wind and the air, with units."""
        air = f"{self.temperature:g} deg C at {self.altitude:g} m" + \
            (f", {self.pressure:g} hPa" if self.pressure is not None else "")
        b = self.bullet
        assert isinstance(b, Bullet)
        return (f"bullet {b.drag_table} BC {b.bc:.3f} lb/in^2; sight {1e3 * self.sight_height:g} "
                f"mm over the bore, zeroed at {self.zero_range:g} m; crosswind {self.crosswind:+g} m/s; air {air}")

    def as_dict(self) -> Dict[str, Any]:
        b = self.bullet
        assert isinstance(b, Bullet)
        return {"bullet": {"mass": b.mass, "diameter": b.diameter, "drag_table": b.drag_table, "bc": b.bc,
                           "source": b.source},
                "sight_height": self.sight_height, "zero_range": self.zero_range, "crosswind": self.crosswind,
                "temperature": self.temperature, "altitude": self.altitude, "pressure": self.pressure}

    def table(self, ranges: Any, muzzle_velocity: float) -> FlightTable:
        """The small-deviation flight table at ``ranges`` (m) for shots of nominal
        ``muzzle_velocity`` (m/s): 11 full solves, cached per (flight, ranges, v0)."""
        r = check_ranges(ranges)
        v0 = bounded("muzzle_velocity", muzzle_velocity, 50.0, 2000.0, "m/s")
        return flight_table(self, tuple(r.tolist()), v0)


@checked_keywords
@dataclass(frozen=True)
class ErrorBudget:
    """The errors of a burst at range beyond the shooter's motion (MODEL.md, "Error
    budget and hit probability at range").

    Parameters
    ----------
    aim_sd_mrad : float
        Aim error, shared by every shot of a burst: normal, this sd per axis (mrad).
    wind_sd : float
        Crosswind error (the shooter's misjudged wind), shared by the burst: normal, sd
        in m/s.
    muzzle_velocity_sd : float
        Muzzle-velocity sd shot to shot (m/s), independent per shot.

    The weapon and ammunition's own dispersion, independent per shot, is the target's
    ``dispersion_mrad`` (:class:`~shoulderfire.Target`), as everywhere else.
    """

    aim_sd_mrad: float = 0.0
    wind_sd: float = 0.0
    muzzle_velocity_sd: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "aim_sd_mrad", bounded("aim_sd_mrad", self.aim_sd_mrad, 0.0, 100.0, "mrad"))
        object.__setattr__(self, "wind_sd", bounded("wind_sd", self.wind_sd, 0.0, 20.0, "m/s"))
        object.__setattr__(self, "muzzle_velocity_sd",
                           bounded("muzzle_velocity_sd", self.muzzle_velocity_sd, 0.0, 200.0, "m/s"))

    def describe(self) -> str:
        return (f"aim error {self.aim_sd_mrad:g} mrad per axis and crosswind error {self.wind_sd:g} m/s (per burst); "
                f"muzzle-velocity sd {self.muzzle_velocity_sd:g} m/s (per shot)")

    def as_dict(self) -> Dict[str, float]:
        return {"aim_sd_mrad": self.aim_sd_mrad, "wind_sd": self.wind_sd, "muzzle_velocity_sd": self.muzzle_velocity_sd}


@checked_keywords
@dataclass(frozen=True)
class Engagement:
    """A target at range with the bullet's flight and the burst's error budget: what
    the hits-at-range outputs (``range_hit_first``, ``range_hit_any``,
    ``range_hits_expected``) and the range card need. Pass it as ``target=`` to any
    analysis.

    Parameters
    ----------
    target : Target or str
        The target (its ``dispersion_mrad`` is the per-shot dispersion) or a named one
        (:data:`shoulderfire.inputs.target.TARGETS`, without dispersion).
    flight : Flight
    budget : ErrorBudget
    ranges : sequence of float, optional
        Ranges (m) over which the outputs are averaged ("at one or several ranges"); by
        default the analysis's ``range_m``.
    sights : {"zero", "range"}
        ``"zero"`` (default): the sights stay at the zero range (battle-sight zero), so
        the bullet's drop and the mean crosswind's drift move the shots at other ranges.
        ``"range"``: the sights are set for each range and the mean wind, so the nominal
        shot hits the point of aim (the aim and wind errors remain).
    """

    target: Any = "standing"
    flight: Flight = Flight()
    budget: ErrorBudget = ErrorBudget()
    ranges: Optional[Tuple[float, ...]] = None
    sights: str = "zero"

    def __post_init__(self) -> None:
        from .target import Target

        if isinstance(self.target, str):
            object.__setattr__(self, "target", Target.named(self.target))
        elif not isinstance(self.target, Target):
            raise InputTypeError(f"`target` must be a shoulderfire.Target or a target name, got "
                                 f"{type(self.target).__name__}")
        if not isinstance(self.flight, Flight):
            raise InputTypeError(f"`flight` must be a shoulderfire.inputs.flight.Flight, got "
                                 f"{type(self.flight).__name__}")
        choice("sights", self.sights, SIGHTS)
        if not isinstance(self.budget, ErrorBudget):
            raise InputTypeError(f"`budget` must be a shoulderfire.inputs.flight.ErrorBudget, got "
                                 f"{type(self.budget).__name__}")
        if self.ranges is not None:
            object.__setattr__(self, "ranges", tuple(check_ranges(self.ranges).tolist()))

    def describe(self) -> str:
        sights = "sights at the zero" if self.sights == "zero" else "sights set for each range and the mean wind"
        return f"{self.target.describe()}; {self.flight.describe()}; {sights}; {self.budget.describe()}"


#: The most ranges one table or card takes: each costs a flight solve per muzzle velocity
#: and a hit integration per row, so a grid of a millimetre over kilometres (3 million
#: ranges) would run for minutes without a word; sized up front instead.
MAX_RANGES = 2000


def check_ranges(spec: Union[str, float, Sequence[float]]) -> np.ndarray:
    """Ranges (m) as a 1-D array, from one range, a list or a ``"start:stop:step"``
    string (stop included), each > 0 and at most MAX_FLIGHT_RANGE, at most MAX_RANGES."""
    r = ranges_from(spec) if isinstance(spec, str) else \
        float_array("ranges", spec, 1) if np.ndim(spec) else np.array([real("ranges", spec)])
    if r.size == 0 or not np.all((r > 0) & (r <= MAX_FLIGHT_RANGE)):
        raise InputError(f"`ranges` must be > 0 and <= {MAX_FLIGHT_RANGE:g} m, got {r.tolist()}", field="ranges")
    if r.size > MAX_RANGES:
        raise InputError(f"`ranges` holds {r.size:,} ranges; at most {MAX_RANGES:,}", field="ranges")
    return r


def ranges_from(spec: Union[str, Sequence[float]]) -> np.ndarray:
    """Ranges (m) from a list or a ``"start:stop:step"`` string (stop included)."""
    if isinstance(spec, str):
        try:
            parts = [float(p) for p in spec.split(":")] if ":" in spec else [float(p) for p in spec.split(",")]
        except ValueError:
            raise InputError(f"`ranges` must be 'start:stop:step' or a comma list in m, got {spec!r}") from None
        if ":" in spec:
            if len(parts) != 3 or parts[2] <= 0 or parts[1] < parts[0]:
                raise InputError(f"`ranges` 'start:stop:step' needs step > 0 and stop >= start, got {spec!r}")
            n = int(math.floor((parts[1] - parts[0]) / parts[2] + 1e-9)) + 1
            if n > MAX_RANGES:
                raise InputError(f"`ranges` {spec!r} makes {n:,} ranges; at most {MAX_RANGES:,} (a coarser step)",
                                 field="ranges")
            return parts[0] + parts[2] * np.arange(n)
        return np.array(parts)
    return float_array("ranges", spec, 1)
