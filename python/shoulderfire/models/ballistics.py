"""The bullet's flight from the muzzle to the target: the exterior-ballistics model.

The flight of a :class:`~shoulderfire.inputs.flight.Flight` (MODEL.md's "The bullet's
flight to the target") is solved by py-ballisticcalc (a point-mass model with the standard drag tables, an
optional extra: ``pip install ".[ballistics]"`` from a checkout), on its SciPy DOP853 engine.

The man-gun engine never calls that solver per shot. :func:`flight_table` solves a few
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
crosswind's drift changes with the elevation). tests/models/test_ballistics.py checks it
against full flight solves of every shot; :func:`error_spreads` carries an error budget
through it to the target face.
"""

from __future__ import annotations

import functools
import logging
import math
import warnings
from dataclasses import dataclass, fields, replace
from typing import TYPE_CHECKING, Any, Tuple, cast

import numpy as np

from ..util.errors import InputError

if TYPE_CHECKING:  # the inputs hold these and call this module (Flight.table), not it them
    from ..inputs.ammunition import Bullet
    from ..inputs.flight import ErrorBudget, Flight

__all__ = ["FlightTable", "flight_table", "row_tables", "error_spreads"]

#: Central-difference steps of the sensitivities: launch angle (rad), muzzle velocity
#: (m/s), crosswind (m/s). The offsets are smooth on these scales (the residual of the
#: linear form is second order, ~1e-4 of the offset at 600 m).
_D_ANGLE, _D_V0, _D_WIND = 1e-3, 2.0, 1.0
#: Relative range step of the trajectory's slope.
_D_RANGE = 1e-3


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

    def impacts(self, v_angles: Any, h_angles: Any, dv0: Any = 0.0, dwind: Any = 0.0, *,
                range_major: bool = False, from_nominal: bool = False) -> np.ndarray:
        """Mean impact points (..., ranges, 2) (h, v in m from the point of aim) of
        shots leaving at ``v_angles``, ``h_angles`` (rad, any shape ...) from the zeroed
        bore, with muzzle-velocity and crosswind deviations ``dv0``, ``dwind`` (m/s,
        broadcast against the angles). A table of per-row fields (N, ranges) takes
        angles (N, ...) and gives (N, ..., ranges, 2).

        ``range_major`` gives (ranges, ..., 2) instead, each range's points contiguous
        (as the hit kernel reads them); ``from_nominal`` measures them from the nominal
        shot's point (the drop and drift left out: sights set for the range and the mean
        wind). The core evaluates the form (its terms: ``shoulderfire._core.FLIGHT_TERMS``), in
        one pass per shot."""
        from .. import _core

        va, ha, dv, dw = np.broadcast_arrays(*(np.asarray(x, np.float64) for x in (v_angles, h_angles, dv0, dwind)))
        n_ranges = len(self.ranges)
        if np.ndim(self.drop) == 2 and (va.ndim == 0 or va.shape[0] != self.drop.shape[0]):
            raise InputError(f"a flight table of {self.drop.shape[0]} rows needs angles of shape "
                             f"({self.drop.shape[0]}, ...), got {va.shape}")

        def flat(x: np.ndarray) -> np.ndarray:
            return np.ascontiguousarray(x).reshape(-1)

        terms = [np.ascontiguousarray(getattr(self, t), np.float64).reshape(-1, n_ranges) for t in _core.FLIGHT_TERMS]
        out = _core.flight_impacts(terms, flat(va), flat(ha), flat(dv) if np.any(dv != 0) else None,
                                   flat(dw) if np.any(dw != 0) else None, range_major, from_nominal)
        return out.reshape((n_ranges, *va.shape, 2) if range_major else (*va.shape, n_ranges, 2))


#: The table's fields that vary with the range (all but the ranges and v0).
FIELDS = tuple(f.name for f in fields(FlightTable) if f.name not in ("ranges", "muzzle_velocity"))


#: Distinct muzzle velocities given their own flight table; more are interpolated.
_EXACT_V0 = 16
#: Chebyshev nodes in v0 of the interpolated tables (the offsets are smooth in v0).
_CHEB_NODES = 12



def row_tables(flight: "Flight", ranges: Any, muzzle_velocity: Any) -> FlightTable:
    """One flight table whose fields are (N, ranges) arrays, one row per burst of muzzle
    velocity ``muzzle_velocity`` (N,) (m/s), the weapon zeroed for each row's own
    velocity. Up to 16 distinct velocities get their own table; more (a population
    with a drawn v0) are interpolated between tables at 12 Chebyshev nodes over their
    span (Lagrange; the fields are smooth in v0)."""
    v0 = np.asarray(muzzle_velocity, np.float64)
    uniq, index = np.unique(v0, return_inverse=True)
    if len(uniq) <= _EXACT_V0:
        tables = [flight.table(ranges, float(v)) for v in uniq]
        weights = np.eye(len(uniq))[index]
    else:
        lo, hi = float(uniq[0]), float(uniq[-1])
        nodes = 0.5 * (lo + hi) + 0.5 * (hi - lo) * np.cos(np.pi * (np.arange(_CHEB_NODES) + 0.5) / _CHEB_NODES)
        tables = [flight.table(ranges, float(v)) for v in nodes]
        diff = v0[:, None] - nodes[None, :]
        weights = np.ones((len(v0), len(nodes)))
        for j in range(len(nodes)):
            for m in range(len(nodes)):
                if m != j:
                    weights[:, j] *= diff[:, m] / (nodes[j] - nodes[m])
    stacked = {f: weights @ np.stack([getattr(t, f) for t in tables]) for f in FIELDS}
    return replace(tables[0], muzzle_velocity=float("nan"), **stacked)


def error_spreads(budget: "ErrorBudget", table: FlightTable, dispersion_mrad: float) -> Tuple[np.ndarray, np.ndarray]:
    """The sds on the target face (m) of ``budget``'s errors and the target's
    ``dispersion_mrad`` through ``table``, each (ranges, 2) as (h, v): of the shift
    shared by a burst's shots (aim and wind errors) and of each shot's own scatter
    (dispersion and muzzle velocity; the small h-v correlation of a slower bullet
    drifting more in a crosswind is neglected)."""
    a, d = 1e-3 * budget.aim_sd_mrad, 1e-3 * dispersion_mrad
    shared = np.stack([np.hypot(table.dh_dangle * a, table.dh_dwind * budget.wind_sd),
                       table.dv_dangle * a], axis=-1)
    shot = np.stack([np.hypot(table.dh_dangle * d, table.dh_dv0 * budget.muzzle_velocity_sd),
                     np.hypot(table.dv_dangle * d, table.dv_dv0 * budget.muzzle_velocity_sd)], axis=-1)
    return np.abs(shared), np.abs(shot)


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


def _shot(flight: "Flight", v0: float, crosswind: float) -> Any:
    pbc = _library()
    u = pbc.Unit
    b = cast("Bullet", flight.bullet)  # a name is resolved to a Bullet by Flight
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
def _zero(flight: "Flight", v0: float) -> float:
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
def _solve(flight: "Flight", v0: float, elevation: float, crosswind: float,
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


def flight_table(flight: "Flight", ranges: Tuple[float, ...], v0: float) -> FlightTable:
    """The small-deviation table of ``flight`` at ``ranges`` (m, checked by the caller:
    :meth:`~shoulderfire.inputs.flight.Flight.table`) for shots of nominal muzzle velocity
    ``v0`` (m/s): 11 full solves, cached per (flight, ranges, v0). Its arrays are read-only,
    so that no caller can change the cached table under another."""
    return _table(flight, tuple(ranges), float(v0))


@functools.lru_cache(maxsize=64)
def _table(flight: "Flight", ranges: Tuple[float, ...], v0: float) -> FlightTable:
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
    b = cast("Bullet", flight.bullet)  # a name is resolved to a Bullet by Flight
    # The launch angle a enters as tan(a): S_v is the change per unit tan.
    te = math.tan(_D_ANGLE)
    table = FlightTable(ranges=r, muzzle_velocity=v0, drop=v, drift=h,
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
    for name in FIELDS + ("ranges",):
        getattr(table, name).flags.writeable = False
    return table
