"""What a shoulder-fired weapon, its shooter, its shots and its target plausibly are.

One table, one home: each input field has a range that covers every shoulder-fired
small arm and every adult shooter with a wide margin, and the reasoning or source
behind it. A value outside is not an error (the model is solved as asked), but a
:class:`~shoulderfire.ParameterWarning` says so, because a value far outside is
almost always a unit slip: an impulse in N ms, a time in ms where seconds are meant,
K2 per degree. The per-degree warning (``validation.check_human``) is this table's K2
and C2 lower limits with its own remedy.

The ranges are deliberately wide (an order of magnitude or more past the paper's
Table 1 for the body's springs and dampers, whose published values scatter widely);
they catch slips, they do not judge a design.
"""
from __future__ import annotations

import math
import warnings
from dataclasses import dataclass
from typing import Any, Dict, Mapping, Optional, Tuple

import numpy as np

from .errors import ParameterWarning


@dataclass(frozen=True)
class Range:
    """A plausible closed range [low, high] in ``unit``, and where it comes from."""

    low: float
    high: float
    unit: str
    basis: str

    def holds(self, value: float) -> bool:
        return self.low <= value <= self.high


#: field -> plausible range. Keys are Params / SpatialParams / Burst / solver / Target
#: field names; "free_recoil_velocity" is derived (impulse / MA).
PLAUSIBLE: Dict[str, Range] = {
    # The weapon and the shooter (Params; Table 1 of the paper is MA 4.5 kg, MB 7.5 kg, ...).
    "MA": Range(0.5, 25.0, "kg", "a pistol-calibre carbine (~2 kg) to a machine gun fired from the shoulder "
                "(M249 ~7.5 kg, M60 ~10.5 kg), with margin"),
    "MB": Range(0.5, 30.0, "kg", "two adult arms are ~10 % of body mass (Dempster's segment tables, ~5 % each), "
                "5-12 kg; Table 1 7.5 kg"),
    "IA": Range(1e-3, 5.0, "kg m^2", "a 1 m, 10 kg rod about its centre is 0.83 kg m^2; Table 1 0.2056"),
    "IB": Range(1e-3, 10.0, "kg m^2", "an adult's arms about their centroid; Table 1 0.6349"),
    "K1": Range(100.0, 1e5, "N/m", "shoulder stiffness, Table 1 2000 N/m; published values scatter over about "
                "a decade either side"),
    "K2": Range(5.5, 5500.0, "N m/rad", "Table 1 0.96 N m/deg = 55 N m/rad, a decade below and two above; "
                "below 5.5 is what typing the per-degree value as radians gives"),
    "C1": Range(10.0, 1e4, "N s/m", "Table 1 300 N s/m, a decade and more either side"),
    "C2": Range(6.5, 6500.0, "N m s/rad", "Table 1 1.13 N m s/deg = 64.7 N m s/rad, a decade below and two above"),
    "L0": Range(0.0, 2.0, "m", "arm centroid from the shoulder: under an arm's length; Table 1 0.4 m"),
    "delta0": Range(-0.5, 0.5, "m", "across the bore: within a forearm's reach of it; Table 1 0.02 m"),
    "X0": Range(0.0, 2.0, "m", "weapon centroid from the shoulder: under a rifle's length; Table 1 0.205 m"),
    "delta": Range(-0.5, 0.5, "m", "weapon centroid across the bore: within the weapon; Table 1 0.02 m"),
    "delta_p": Range(-0.5, 0.5, "m", "the gas force's lever arm about the shoulder; Table 1 0.02 m"),
    "theta0": Range(-1.2, 1.2, "rad", "aim within about 70 degrees of the horizontal"),
    "g": Range(9.76, 9.84, "m/s^2", "Earth's surface gravity, equator to pole (0 switches gravity off)"),
    "Lm": Range(0.1, 1.5, "m", "weapon centroid to muzzle: ~0.3 m for a carbine to ~1 m for a long rifle; "
                "MODEL.md's assumed 0.5 m"),
    # The shooter's delayed aim control (MODEL.md "The shooter's active control"; 0 gains: passive).
    "tau_c": Range(0.05, 1.0, "s", "human reaction delays: 0.1-0.25 s (McRuer's effective delays 0.1-0.3 s); "
                   "200 here is most often milliseconds meant"),
    "Kp_theta": Range(1.0, 1e4, "N m/rad", "the crossover-model presets give 100-400 N m/rad (docs/model.md)"),
    "Kd_theta": Range(0.1, 1e3, "N m s/rad", "a lead of up to ~1 s on the proportional gain"),
    "Tmax_theta": Range(0.1, math.inf, "N m", "the torque the trunk and shoulder give to aim corrections: tens "
                        "of N m at most (inf: no saturation)"),
    "Kp_psi": Range(1.0, 1e4, "N m/rad", "the crossover-model presets give 100-600 N m/rad (docs/model.md)"),
    "Kd_psi": Range(0.1, 1e3, "N m s/rad", "a lead of up to ~1 s on the proportional gain"),
    "Tmax_psi": Range(0.1, math.inf, "N m", "as Tmax_theta, about the torso's vertical axis"),
    # The spatial model's yaw (MODEL.md's assumed defaults e 0.05 m, IT 1, K3 80, C3 95).
    "e": Range(-0.5, 0.5, "m", "the bore's lateral offset from the torso axis: within a shoulder's width"),
    "IT": Range(0.05, 20.0, "kg m^2", "an adult torso's yaw inertia is ~1-2 kg m^2 (whole body ~1.5-3)"),
    "K3": Range(1.0, 1e4, "N m/rad", "two decades either side of MODEL.md's assumed 80 N m/rad"),
    "C3": Range(1.0, 1e4, "N m s/rad", "two decades either side of MODEL.md's assumed 95 N m s/rad"),
    "psi0": Range(-1.2, 1.2, "rad", "aim within about 70 degrees of straight ahead"),
    # The shots (Burst).
    "muzzle_velocity": Range(150.0, 1500.0, "m/s", "a subsonic pistol round (~250 m/s) to the fastest rifle "
                             "rounds (~1200 m/s); 5.56x45 ~915-990"),
    "eta": Range(0.0, 1.0, "1", "a brake's axial efficiency on the jet: 0 bare, 0.2-0.5 slotted brakes and "
                 "compensators; above 1 a brake that throws gas back (net forward push)"),
    "kappa_v": Range(-0.5, 0.5, "1", "a port fraction: a few percent for a compensator's top slots, ~0.3 at most"),
    "kappa_h": Range(-0.5, 0.5, "1", "a port fraction: a few percent for a compensator's side bias, ~0.3 at most"),
    "impulse": Range(0.5, 60.0, "N s", "recoil impulse per shot: 9x19 mm ~2.5 N s, 5.56x45 ~6.4, 7.62x51 ~13, "
                     ".50 BMG ~45"),
    "free_recoil_velocity": Range(0.1, 10.0, "m/s", "J / M_A: 1-3 m/s for service rifles, 5-6 m/s for the "
                                  "hardest-kicking shoulder arms"),
    "duration": Range(2e-5, 0.05, "s", "a shot's force pulse lasts a few milliseconds"),
    "barrel_time": Range(2e-5, 0.01, "s", "in-bore time: ~0.3 ms for a pistol, ~1 ms for a rifle (2 L / v0)"),
    "rate_rpm": Range(30.0, 2000.0, "1/min", "cyclic rates of automatic small arms: 400-1200 rpm"),
    "rounds": Range(1, 200, "rounds", "a burst is at most a belt's worth"),
    # The operating group (OperatingGroup; MODEL.md "The operating group": an M16-class rifle's
    # carrier group and buffer, 0.4-0.5 kg, a 400 N/m spring with 0.1 m preload, ~85 mm stroke).
    "m_c": Range(0.05, 3.0, "kg", "carrier group plus buffer: a pistol-calibre carbine's bolt (~0.2 kg) to a "
                 "shoulder-fired machine gun's carrier (~1.5 kg); M16-class 0.4-0.5 kg"),
    "k_s": Range(20.0, 2e4, "N/m", "action springs: tens of N over a stroke of tens of mm, 100-2000 N/m; "
                 "0.4 here is most often kN/m or N/mm meant"),
    "s_pre": Range(0.005, 0.5, "m", "the spring's preload length: a few mm to a few tens of cm (0.1 m default)"),
    "c_f": Range(0.0, 200.0, "N s/m", "the carrier's friction (gas rings, hammer, feeding): a few N s/m"),
    "s_max": Range(0.02, 0.3, "m", "carrier travel to the stop: a cartridge's length plus unlocking, 60-150 mm"),
    "s_feed": Range(0.01, 0.3, "m", "carrier travel that feeds the next round: under the stroke"),
    "k_b": Range(1e4, 1e9, "N/m", "buffer stops: a rubber bumper to steel on steel"),
    "c_b": Range(0.0, 1e4, "N s/m", "buffer stop damping: restitution 0.1-0.9 over a ~1 ms contact"),
    "J_c": Range(0.1, 30.0, "N s", "the gas drive's impulse on the carrier: a few N s (2.6 default); "
                 "2600 here is most often N ms meant"),
    "t_port": Range(0.0, 5e-3, "s", "the bullet reaches the port within the barrel time, about a millisecond; "
                    "0.8 here is most often milliseconds meant"),
    "d_c": Range(1e-4, 0.02, "s", "the drive lasts about as long as the port pressure: milliseconds"),
    "t_lock": Range(0.0, 0.1, "s", "lock time, sear release to firing: a few milliseconds (8 ms default)"),
    # Round two (the port drive, the loads along the path, the grip; docs/mechanism.md).
    "barrel_length": Range(0.1, 1.2, "m", "from the bolt face: a 4-inch pistol barrel to a 40-inch rifle; 10.3-20 in "
                           "(0.26-0.51 m) for the AR-15/M16 family; 20 here is most often inches meant"),
    "port_distance": Range(0.05, 1.0, "m", "the gas port from the bolt face: pistol 4 in to rifle 12-13 in "
                           "(0.10-0.33 m)"),
    "tube_length": Range(0.0, 1.0, "m", "the gas tube: port to key, 6.75-15 in (0.17-0.38 m)"),
    "gas_speed": Range(100.0, 3000.0, "m/s", "the speed of the propellant gas's pressure front: about the sound "
                       "speed of hot gas, ~1000 m/s"),
    "V_0": Range(1e-8, 1e-4, "m^3", "the carrier's gas chamber in battery: a fraction of a cm^3 to a few cm^3"),
    "A_k": Range(1e-6, 1e-3, "m^2", "the carrier's area under the chamber: a 0.5 in bore is 1.27e-4 m^2"),
    "gamma": Range(1.1, 1.4, "1", "propellant gas's ratio of heats: ~1.25"),
    "kappa": Range(1e-6, 1e-2, "m^3/s", "the port's inflow constant, fitted to 4.9e-4 (docs/mechanism.md)"),
    "tau_leak": Range(1e-4, math.inf, "s", "the chamber's leak past the gas rings: milliseconds (inf: sealed)"),
    "tau_vent": Range(1e-5, 0.01, "s", "the vented chamber empties in a fraction of a millisecond"),
    "s_vent": Range(1e-3, 0.05, "m", "the carrier's travel before its exhaust ports open: millimetres"),
    "F_h": Range(0.0, 500.0, "N", "the hammer's force on the carrier: tens of N"),
    "F_st": Range(0.0, 500.0, "N", "stripping and chambering a round: tens of N"),
    "F_cam": Range(0.0, 500.0, "N", "the cam's lock-up: tens of N"),
    "F_fr": Range(0.0, 200.0, "N", "Coulomb friction of the carrier: a few N"),
    "s_h0": Range(0.0, 0.3, "m", "inside the stroke"),
    "s_h1": Range(0.0, 0.3, "m", "inside the stroke"),
    "s_lock": Range(0.0, 0.3, "m", "inside the stroke"),
    "s_u": Range(0.0, 0.05, "m", "the cam's dwell: a few mm"),
    "m_bolt": Range(0.0, 1.0, "kg", "the bolt: ~0.05 kg in an M16-class rifle"),
    "K_g": Range(0.0, 1e5, "N/m", "the hands' grip along the bore: none to a stiff hold (a guess: no source)"),
    "C_g": Range(0.0, 1e4, "N s/m", "the grip's damping"),
    "pull_interval": Range(0.05, 10.0, "s", "semi-automatic trigger pulls: 2-6 a second when rapid, seconds "
                           "when aimed"),
    # The solve and the target.
    "t_end": Range(1e-3, 60.0, "s", "a burst lasts seconds; 300 here is most often milliseconds meant"),
    "width": Range(0.05, 5.0, "m", "a head (0.2 m) to a vehicle (a few m)"),
    "height": Range(0.05, 5.0, "m", "a head (0.25 m) to a vehicle (a few m)"),
    "range_m": Range(1.0, 2000.0, "m", "shoulder-fired small arms engage out to ~800 m, with margin"),
    "dispersion_mrad": Range(0.0, 10.0, "mrad", "a rifle and its ammunition: 0.3-1 mrad sd"),
}

#: Fields whose exact 0 means "off", an idealisation rather than a slip (g = 0: no
#: gravity; K1 = 0: no shoulder spring; impulse = 0: no shot).
_OFF = {n: 0.0 for n in ("g", "K1", "K2", "C1", "C2", "K3", "C3", "impulse", "free_recoil_velocity",
                         "Kp_theta", "Kd_theta", "Kp_psi", "Kd_psi", "J_c")}
#: Fields that must be > 0: a value <= 0 is the validators' error, not a warning here.
_POSITIVE = ("MA", "MB", "IA", "IB", "IT", "duration", "barrel_time", "rate_rpm", "rounds", "t_end", "width",
             "height", "range_m", "m_c", "k_s", "s_max", "s_feed", "k_b", "d_c", "pull_interval")
#: Fields whose low limit ``validation.check_human`` reports, with the per-degree remedy.
_OWN_LOW = ("K2", "C2")


def _fmt(value: float) -> str:
    return f"{value:.4g}"


def outside(name: str, value: float, full: bool = False) -> bool:
    """Whether one value of field ``name`` lies outside its plausible range, by :func:`check`'s
    rule (a field's off value, and a positive field's non-positive one, which its validator
    refuses, are not reported; K2's and C2's low limits, which ``validation.check_human``
    reports with the per-degree remedy, only with ``full``)."""
    rng = PLAUSIBLE.get(name)
    if rng is None or not math.isfinite(value):
        return False
    low = -math.inf if name in _OWN_LOW and not full else rng.low
    return not (low <= value <= rng.high or value == _OFF.get(name) or (value <= 0 and name in _POSITIVE))


def check(values: Mapping[str, Any], what: str = "", stacklevel: int = 3,
          skip: Tuple[str, ...] = ()) -> None:
    """Warn (ParameterWarning) for each field of ``values`` (scalars or columns) outside
    its plausible range; ``skip`` names fields another check already warned about."""
    for name, value in values.items():
        rng = PLAUSIBLE.get(name)
        if rng is None or name in skip:
            continue
        low = -math.inf if name in _OWN_LOW else rng.low
        if type(value) is float or type(value) is int:  # the common case, fast
            if not outside(name, value):
                continue
            bad, count = float(value), 1
        else:
            v = np.asarray(value, dtype=np.float64)
            # Two reductions decide the common case (all inside) without the masks below,
            # a tenth of a batch's Python time at 10^6 rows; NaN or inf takes the masks.
            if v.size == 0 or low <= v.min() and v.max() <= rng.high:
                continue
            mask = np.isfinite(v) & ((v < low) | (v > rng.high))
            if name in _OFF:
                mask &= v != _OFF[name]
            if name in _POSITIVE:
                mask &= v > 0
            if not mask.any():
                continue
            bad, count = float(v[mask].flat[0]), int(mask.sum())
        if not math.isfinite(bad):
            continue
        more = f" (and {count - 1} more rows)" if count > 1 else ""
        where = f"{what}: " if what else ""
        warnings.warn(f"{where}{name} = {_fmt(bad)} {rng.unit}{more} is outside the plausible range "
                      f"{_fmt(rng.low)} to {_fmt(rng.high)} {rng.unit} ({rng.basis}); check its unit",
                      ParameterWarning, stacklevel=stacklevel)


def check_box(bounds: Mapping[str, Tuple[float, float]], what: str, stacklevel: int = 3) -> None:
    """Warn once for each field whose range ``(low, high)`` (an analysis' design box)
    reaches outside the plausible one; the batches inside the analysis do not warn."""
    check({n: np.array(lims, dtype=np.float64) for n, lims in bounds.items()}, what, stacklevel=stacklevel + 1)


def check_free_recoil(impulse: Any, ma: Any, stacklevel: int = 3) -> None:
    """Warn when the free-recoil velocity J / M_A (m/s) is implausible for a weapon fired
    from the shoulder (an impulse or a mass in the wrong unit)."""
    if type(impulse) is float and type(ma) is float and ma > 0:  # one shot of one weapon: fast
        v_free = impulse / ma
        rng = PLAUSIBLE["free_recoil_velocity"]
        if rng.low <= v_free <= rng.high or v_free == 0.0:
            return
    with np.errstate(all="ignore"):
        v = np.asarray(impulse, dtype=np.float64) / np.asarray(ma, dtype=np.float64)
    check({"free_recoil_velocity": float(v) if v.ndim == 0 else v}, stacklevel=stacklevel + 1)


def off_value(name: str) -> Optional[float]:
    """The value of field ``name`` that switches its effect off (0 for a gain or a
    spring), where it has one: a fit's search may reach it although the range does not."""
    return _OFF.get(name)


def table_rows() -> list:
    """The table as rows (field, low, high, unit, basis), for the docs and ``shoulderfire outputs``."""
    return [{"field": n, "low": r.low, "high": r.high, "unit": r.unit, "basis": r.basis}
            for n, r in PLAUSIBLE.items()]


def describe(name: str) -> Optional[str]:
    """"low to high unit" for a field, or None."""
    r = PLAUSIBLE.get(name)
    return None if r is None else f"{_fmt(r.low)} to {_fmt(r.high)} {r.unit}"
