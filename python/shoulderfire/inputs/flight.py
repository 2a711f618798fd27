"""The bullet's flight from the muzzle to the target, and the errors of a burst at range.

:class:`Flight` holds the exterior-ballistics setting of MODEL.md's "The bullet's flight
to the target": the bullet (a drag table and ballistic coefficient), the sight's height
over the bore, the zero range, a constant crosswind and the atmosphere. The flight itself
is solved by py-ballisticcalc (a point-mass model with the standard drag tables, an
optional extra: ``pip install ".[ballistics]"`` from a checkout), on its SciPy DOP853 engine.

The man-gun engine never calls that solver per shot. :meth:`Flight.table` solves a few
full trajectories per muzzle velocity (the zeroed nominal shot and its central
differences) and returns a :class:`FlightTable`: the nominal offsets and their
sensitivities at each range (11 solves), MODEL.md's small-deviation form. A shot that leaves with
vertical and horizontal angles (a_v, a_h) from the zeroed bore, a muzzle-velocity
deviation dv0 and a crosswind deviation dw lands, from the point of aim, at

    v = drop(R) + S_v tan(a_v) + S_vv tan(a_v)^2 / 2 + V_hh tan(a_h)^2 / 2
        + dv/dv0 dv0 + d2v/dv0^2 dv0^2 / 2
    h = drift(R) + R tan(a_h) + H_v tan(a_v) + H_vv tan(a_v)^2 / 2
        + dh/dw dw + dh/dv0 dv0 + d2h/dv0^2 dv0^2 / 2 + d2h/dw dv0 dw dv0

(h right, v up, m; every coefficient from central differences of the solver, but R,
exact for a turn about the vertical in still air; V_hh = R dv/dR: a turned shot travels
R sqrt(1 + tan^2 a_h) to the target plane and drops that much further; H_v, H_vv: a
crosswind's drift changes with the elevation). tests/inputs/test_flight.py checks it against full flight solves of every
shot. :class:`ErrorBudget` adds the errors a range card integrates over.
"""
from __future__ import annotations

import functools
import logging
import math
import warnings
from dataclasses import dataclass
from typing import Any, Dict, Optional, Sequence, Tuple, Union

import numpy as np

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

#: Central-difference steps of the sensitivities: launch angle (rad), muzzle velocity
#: (m/s), crosswind (m/s). The offsets are smooth on these scales (the residual of the
#: linear form is second order, ~1e-4 of the offset at 600 m).
_D_ANGLE, _D_V0, _D_WIND = 1e-3, 2.0, 1.0
#: Relative range step of the trajectory's slope.
_D_RANGE = 1e-3


def _bullet(value: Any) -> Bullet:
    if isinstance(value, Bullet):
        return value
    if isinstance(value, str):
        if value not in CARTRIDGES:
            raise InputError(f"`bullet`: unknown cartridge {value!r}; named cartridges: {tuple(CARTRIDGES)}, "
                             "or give a shoulderfire.ammunition.Bullet")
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
        A named cartridge of :data:`shoulderfire.ammunition.CARTRIDGES` (its bullet's
        drag table and BC) or a :class:`~shoulderfire.ammunition.Bullet`. Default the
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

    def table(self, ranges: Any, muzzle_velocity: float) -> "FlightTable":
        """The small-deviation flight table at ``ranges`` (m) for shots of nominal
        ``muzzle_velocity`` (m/s): 11 full solves, cached per (flight, ranges, v0)."""
        r = check_ranges(ranges)
        v0 = bounded("muzzle_velocity", muzzle_velocity, 50.0, 2000.0, "m/s")
        return _table(self, tuple(r.tolist()), v0)


@dataclass(frozen=True)
class FlightTable:
    """The flight's small-deviation form at a set of ranges (arrays of shape (ranges,)).

    Attributes
    ----------
    ranges : ndarray
        Ranges (m).
    muzzle_velocity : float
        The nominal muzzle velocity (m/s) the weapon was zeroed with.
    drop, drift : ndarray
        The nominal shot's vertical offset from the point of aim (m, + up: the drop
        relative to the sight line, positive inside the zero) and its drift in the mean
        crosswind (m, + right).
    dv_dangle, dh_dangle : ndarray
        Offsets per tan of the launch angle from the zeroed bore (m/rad): vertical from
        the solver, horizontal R.
    d2v_dhangle2 : ndarray
        R times the nominal trajectory's slope dv/dR at R (m/rad^2).
    d2v_dangle2, dh_dvangle, d2h_dvangle2 : ndarray
        The vertical offset's curvature in tan(a_v) and the crosswind drift's change with
        it (m/rad, m/rad^2): the terms that keep a climb of tens of mrad within 1 %.
    dv_dv0, dh_dv0 : ndarray
        Offsets per m/s of muzzle velocity (m per m/s).
    d2v_dv02, d2h_dv02 : ndarray
        Their second derivatives (m per (m/s)^2), for velocity deviations of tens of m/s.
    dh_dwind : ndarray
        Horizontal offset per m/s of crosswind (m per m/s).
    dh_dwind_dv0 : ndarray
        Its change per m/s of muzzle velocity (m per (m/s)^2): a slower bullet drifts
        more, the one cross term the 1 % check needs.
    time, velocity, energy : ndarray
        The nominal shot's time of flight (s), remaining velocity (m/s) and energy (J).
    """

    ranges: np.ndarray
    muzzle_velocity: float
    drop: np.ndarray
    drift: np.ndarray
    dv_dangle: np.ndarray
    dh_dangle: np.ndarray
    d2v_dangle2: np.ndarray
    d2v_dhangle2: np.ndarray
    dh_dvangle: np.ndarray
    d2h_dvangle2: np.ndarray
    dv_dv0: np.ndarray
    dh_dv0: np.ndarray
    d2v_dv02: np.ndarray
    d2h_dv02: np.ndarray
    dh_dwind: np.ndarray
    dh_dwind_dv0: np.ndarray
    time: np.ndarray
    velocity: np.ndarray
    energy: np.ndarray

    def impacts(self, v_angles: Any, h_angles: Any, dv0: Any = 0.0, dwind: Any = 0.0) -> np.ndarray:
        """Mean impact points (..., ranges, 2) (h, v in m from the point of aim) of
        shots leaving at ``v_angles``, ``h_angles`` (rad, any shape ...) from the zeroed
        bore, with muzzle-velocity and crosswind deviations ``dv0``, ``dwind`` (m/s,
        broadcast against the angles). A table of per-row fields (N, ranges) takes
        angles (N, K) and gives (N, K, ranges, 2)."""
        tv = np.tan(np.asarray(v_angles, np.float64))[..., None]
        th = np.tan(np.asarray(h_angles, np.float64))[..., None]
        dv0 = np.asarray(dv0, np.float64)[..., None]
        dwind = np.asarray(dwind, np.float64)[..., None]
        rowwise = np.ndim(self.drop) == 2

        def f(name: str) -> np.ndarray:
            x = getattr(self, name)
            return x[:, None, :] if rowwise else x

        v = f("drop") + (f("dv_dangle") + 0.5 * f("d2v_dangle2") * tv) * tv + 0.5 * f("d2v_dhangle2") * th * th \
            + (f("dv_dv0") + 0.5 * f("d2v_dv02") * dv0) * dv0
        h = f("drift") + f("dh_dangle") * th + (f("dh_dvangle") + 0.5 * f("d2h_dvangle2") * tv) * tv \
            + (f("dh_dwind") + f("dh_dwind_dv0") * dv0) * dwind + (f("dh_dv0") + 0.5 * f("d2h_dv02") * dv0) * dv0
        return np.stack(np.broadcast_arrays(h, v), axis=-1)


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
    v0_sd : float
        Muzzle-velocity sd shot to shot (m/s), independent per shot.

    The weapon and ammunition's own dispersion, independent per shot, is the target's
    ``dispersion_mrad`` (:class:`~shoulderfire.Target`), as everywhere else.
    """

    aim_sd_mrad: float = 0.0
    wind_sd: float = 0.0
    v0_sd: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "aim_sd_mrad", bounded("aim_sd_mrad", self.aim_sd_mrad, 0.0, 100.0, "mrad"))
        object.__setattr__(self, "wind_sd", bounded("wind_sd", self.wind_sd, 0.0, 20.0, "m/s"))
        object.__setattr__(self, "v0_sd", bounded("v0_sd", self.v0_sd, 0.0, 200.0, "m/s"))

    def describe(self) -> str:
        return (f"aim error {self.aim_sd_mrad:g} mrad per axis and crosswind error {self.wind_sd:g} m/s (per burst); "
                f"muzzle-velocity sd {self.v0_sd:g} m/s (per shot)")

    def as_dict(self) -> Dict[str, float]:
        return {"aim_sd_mrad": self.aim_sd_mrad, "wind_sd": self.wind_sd, "v0_sd": self.v0_sd}

    def spreads(self, table: FlightTable, dispersion_mrad: float) -> Tuple[np.ndarray, np.ndarray]:
        """The sds on the target face (m), each (ranges, 2) as (h, v): of the shift
        shared by a burst's shots (aim and wind errors) and of each shot's own scatter
        (dispersion and muzzle velocity; the small h-v correlation of a slower bullet
        drifting more in a crosswind is neglected)."""
        a, d = 1e-3 * self.aim_sd_mrad, 1e-3 * dispersion_mrad
        shared = np.stack([np.hypot(table.dh_dangle * a, table.dh_dwind * self.wind_sd),
                           table.dv_dangle * a], axis=-1)
        shot = np.stack([np.hypot(table.dh_dangle * d, table.dh_dv0 * self.v0_sd),
                         np.hypot(table.dv_dangle * d, table.dv_dv0 * self.v0_sd)], axis=-1)
        return np.abs(shared), np.abs(shot)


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
        (:data:`shoulderfire.target.TARGETS`, without dispersion).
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
            raise InputTypeError(f"`flight` must be a shoulderfire.flight.Flight, got {type(self.flight).__name__}")
        choice("sights", self.sights, SIGHTS)
        if not isinstance(self.budget, ErrorBudget):
            raise InputTypeError(f"`budget` must be a shoulderfire.flight.ErrorBudget, got "
                                 f"{type(self.budget).__name__}")
        if self.ranges is not None:
            object.__setattr__(self, "ranges", tuple(check_ranges(self.ranges).tolist()))

    def describe(self) -> str:
        sights = "sights at the zero" if self.sights == "zero" else "sights set for each range and the mean wind"
        return f"{self.target.describe()}; {self.flight.describe()}; {sights}; {self.budget.describe()}"


# --------------------------------------------------------------------------------------
# The solver (py-ballisticcalc), behind three cached functions.

def _library() -> Any:
    try:
        import py_ballisticcalc as pbc
    except ImportError:  # pragma: no cover - the extra is installed wherever the tests run
        from ..util.extras import install_hint

        raise ImportError(f"the bullet's flight needs py-ballisticcalc: {install_hint('ballistics')}") \
            from None
    logging.getLogger("py_balcalc").setLevel(logging.WARNING)  # it logs every engine load at INFO
    return pbc


@functools.lru_cache(maxsize=8)
def _calculator() -> Any:
    pbc = _library()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)
        # DOP853 at tight tolerances: the flight is ~100x more accurate than the 1 mm the
        # range card needs, and a solve still takes ~3 ms.
        return pbc.Calculator(engine=pbc.SciPyIntegrationEngine,
                              config={"integration_method": "DOP853", "relative_tolerance": 1e-10,
                                      "absolute_tolerance": 1e-12})


def _shot(flight: Flight, v0: float, crosswind: float) -> Any:
    pbc = _library()
    u = pbc.Unit
    b = flight.bullet
    assert isinstance(b, Bullet)
    dm = pbc.DragModel(b.bc, getattr(pbc, f"Table{b.drag_table}"), u.Kilogram(b.mass), u.Meter(b.diameter),
                       u.Meter(4 * b.diameter))
    atmo = pbc.Atmo(altitude=u.Meter(flight.altitude), temperature=u.Celsius(flight.temperature),
                    pressure=None if flight.pressure is None else u.hPa(flight.pressure))
    winds = [pbc.Wind(velocity=u.MPS(abs(crosswind)), direction_from=u.Degree(90.0 if crosswind >= 0 else 270.0),
                      until_distance=u.Meter(1e5))] if crosswind else None
    # twist 0: no spin drift (MODEL.md's flight is point mass); no latitude: no Coriolis.
    weapon = pbc.Weapon(sight_height=u.Meter(flight.sight_height), twist=u.Inch(0))
    return pbc.Shot(ammo=pbc.Ammo(dm, u.MPS(v0)), atmo=atmo, weapon=weapon, winds=winds)


@functools.lru_cache(maxsize=64)
def _zero(flight: Flight, v0: float) -> float:
    """The zeroed bore's elevation over the sight line (rad): nominal v0, still air."""
    pbc = _library()
    shot = _shot(flight, v0, 0.0)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", DeprecationWarning)
            return float(_calculator().set_weapon_zero(shot, pbc.Unit.Meter(flight.zero_range)) >> pbc.Unit.Radian)
    except (pbc.exceptions.ZeroFindingError, pbc.exceptions.RangeError, pbc.exceptions.OutOfRangeError) as e:
        raise InputError(f"`zero_range` = {flight.zero_range:g} m is beyond this bullet's reach at {v0:g} m/s "
                         f"({type(e).__name__})") from None


@functools.lru_cache(maxsize=512)
def _solve(flight: Flight, v0: float, elevation: float, crosswind: float,
           ranges: Tuple[float, ...]) -> Tuple[np.ndarray, ...]:
    """(v, h, time, velocity) at ``ranges`` of a bullet at v0 leaving at ``elevation``
    (rad) over the sight line, in ``crosswind``; h positive right."""
    pbc = _library()
    u = pbc.Unit
    shot = _shot(flight, v0, crosswind)
    shot.weapon.zero_elevation = u.Radian(elevation)
    far = max(ranges)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)
        # Records every 5 m (closer for short ranges), interpolated by the library's PCHIP:
        # within 2e-6 m of a solve ending at the range itself, at a quarter of the cost.
        step = min(5.0, 0.5 * min(ranges))
        end = (math.floor(far / step) + 2) * step  # records a step past the farthest range
        hit = _calculator().fire(shot, u.Meter(end), u.Meter(step), raise_range_error=False)
        out = np.empty((4, len(ranges)))
        for j, r in enumerate(ranges):
            try:
                p = hit.get_at("distance", u.Meter(r))
            except ArithmeticError:
                raise InputError(f"`ranges`: {r:g} m is beyond this bullet's reach at {v0:g} m/s (it falls below "
                                 "the solver's minimum velocity or height first)") from None
            out[:, j] = (p.height >> u.Meter, p.windage >> u.Meter, p.time, p.velocity >> u.MPS)
    return out[0], out[1], out[2], out[3]


@functools.lru_cache(maxsize=64)
def _table(flight: Flight, ranges: Tuple[float, ...], v0: float) -> FlightTable:
    z, w = _zero(flight, v0), flight.crosswind
    n = len(ranges)
    # The nominal shot also a hair beyond each range: the trajectory's slope there.
    ext = _solve(flight, v0, z, w, ranges + tuple(r * (1.0 + _D_RANGE) for r in ranges))
    v, h, t, vel = (a[:n] for a in ext)
    slope = (ext[0][n:] - v) / (np.asarray(ranges) * _D_RANGE)
    up, down = _solve(flight, v0, z + _D_ANGLE, w, ranges), _solve(flight, v0, z - _D_ANGLE, w, ranges)
    fast, slow = _solve(flight, v0 + _D_V0, z, w, ranges), _solve(flight, v0 - _D_V0, z, w, ranges)
    right, left = _solve(flight, v0, z, w + _D_WIND, ranges), _solve(flight, v0, z, w - _D_WIND, ranges)
    # The drift per m/s of wind at v0 +- dV (forward in the wind: the drift is linear in it to ~1e-4).
    fast_w = _solve(flight, v0 + _D_V0, z, w + _D_WIND, ranges)
    slow_w = _solve(flight, v0 - _D_V0, z, w + _D_WIND, ranges)
    d_fast, d_slow = (fast_w[1] - fast[1]) / _D_WIND, (slow_w[1] - slow[1]) / _D_WIND
    r = np.asarray(ranges)
    b = flight.bullet
    assert isinstance(b, Bullet)
    # The launch angle a enters as tan(a): S_v is the change per unit tan.
    te = math.tan(_D_ANGLE)
    return FlightTable(ranges=r, muzzle_velocity=v0, drop=v, drift=h,
                       dv_dangle=(up[0] - down[0]) / (2.0 * te), dh_dangle=r.copy(),
                       d2v_dangle2=(up[0] - 2.0 * v + down[0]) / te ** 2, d2v_dhangle2=r * slope,
                       dh_dvangle=(up[1] - down[1]) / (2.0 * te),
                       d2h_dvangle2=(up[1] - 2.0 * h + down[1]) / te ** 2,
                       dv_dv0=(fast[0] - slow[0]) / (2.0 * _D_V0), dh_dv0=(fast[1] - slow[1]) / (2.0 * _D_V0),
                       d2v_dv02=(fast[0] - 2.0 * v + slow[0]) / _D_V0 ** 2,
                       d2h_dv02=(fast[1] - 2.0 * h + slow[1]) / _D_V0 ** 2,
                       dh_dwind=(right[1] - left[1]) / (2.0 * _D_WIND),
                       dh_dwind_dv0=(d_fast - d_slow) / (2.0 * _D_V0), time=t, velocity=vel,
                       energy=0.5 * b.mass * vel ** 2)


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
