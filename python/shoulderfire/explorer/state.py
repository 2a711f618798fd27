"""The explorer's controls and what it computes for them, with no web framework: one
state (the page's controls) in, the views' data out.

A state is *sparse*: it holds the presets chosen (``control``, ``device``,
``cartridge``, ``target``, ``model``, ``method``) and the fields the user set. A field it
does not hold takes the value its preset gives it (the ``trained`` control's gains for
this shooter's plant, a muzzle device's fractions, a cartridge's impulse), else its
default. A field it holds overrides its preset. Every view answers with ``shown``: the
value of every control as solved, so the page shows exactly what was solved, and
``overridden``: the fields given that a preset would otherwise have set.

The state is built by the same functions as ``shoulderfire simulate --config``
(:mod:`shoulderfire.command.config`), so the page's inputs are checked by the API's own
rules, a bad value comes back with its field (:attr:`InputError.field`), and its TOML
export (:func:`scenario_toml`) reproduces the page's numbers through the CLI and the API.
"""
from __future__ import annotations

import math
import threading
import warnings
from dataclasses import dataclass
from typing import Any, Callable, Dict, List, Mapping, Optional, Sequence, Tuple

import numpy as np

from ..inputs.ammunition import CARTRIDGES
from ..inputs.burst import BURST_DEFAULTS
from ..inputs.control import CONTROLS
from ..inputs.devices import DEVICES
from ..inputs.gas_port import GAS_PORTS, UPPERS
from ..inputs.mechanism import BUFFERS, DEFAULT_PULL_INTERVAL, FIRE_MODES, GAS_SYSTEMS, GROUP_DEFAULTS, LOWERS
from ..inputs.params import MODELS, SpatialParams
from ..inputs.target import TARGETS
from ..solve.simulation import METHODS, SOLVER_DEFAULTS
from ..util.errors import InputError
from .work import (
    CANCEL_CHUNK,
    STEP_BUDGET,
    Cancelled,
    RequestError,
    StateError,
    Work,
    no_work,
    over_budget,
)

#: Caps that keep one request from pinning the server (the page reads them from the schema).
MAX_ROUNDS = 60
MAX_POPULATION = 5000
MAX_OAT_POINTS = 11
#: Samples of the curves.
CURVE_POINTS = 400
@dataclass(frozen=True)
class Control:
    """One control of the page: its key in the state, its group and label, the SI value's
    display unit and scale (display = scale x SI), a slider range in display units (none:
    typed entry only) or a list of choices, the default (SI), the preset control that
    fills it (``filled_by``), whether the slider is logarithmic, and whether the value
    may be infinite (a saturation that is off)."""

    key: str
    group: str
    label: str
    unit: str = ""
    scale: float = 1.0
    low: Optional[float] = None
    high: Optional[float] = None
    default: Any = None
    choices: Optional[Tuple[str, ...]] = None
    spatial: bool = False
    filled_by: Optional[str] = None
    log: bool = False
    integer: bool = False
    infinite: bool = False

    def as_dict(self) -> Dict[str, Any]:
        d = dict(self.__dict__)
        d["choices"] = list(self.choices) if self.choices else None
        d["default"] = _json_number(self.default)
        return d


def _json_number(v: Any) -> Any:
    """Strict JSON has no infinities: an infinite value travels as the string "inf"."""
    if isinstance(v, float) and math.isinf(v):
        return "inf" if v > 0 else "-inf"
    return v


def _field(key: str, group: str, unit: str, scale: float, low: float, high: float, *, spatial: bool = False,
           filled_by: Optional[str] = None, log: bool = False, infinite: bool = False) -> Control:
    return Control(key, group, SpatialParams.DESCRIPTIONS[key], unit, scale, low, high,
                   float(getattr(SpatialParams(), key)), spatial=spatial, filled_by=filled_by, log=log,
                   infinite=infinite)


def _burst(key: str, label: str, unit: str, scale: float, low: float, high: float, **kw: Any) -> Control:
    return Control(key, kw.pop("group", "ammunition"), label, unit, scale, low, high, BURST_DEFAULTS[key], **kw)


def _mechanism(key: str, label: str, unit: str, scale: float, low: float, high: float, **kw: Any) -> Control:
    default = DEFAULT_PULL_INTERVAL if key == "pull_interval" else GROUP_DEFAULTS[key]
    return Control(key, "mechanism", label, unit, scale, low, high, default, **kw)


#: The page's controls, grouped as a person thinks about them. A range spanning a decade
#: or more has a logarithmic slider.
CONTROLS_TABLE: Tuple[Control, ...] = (
    _field("K1", "shooter", "N/m", 1.0, 500.0, 6000.0, log=True),
    _field("K2", "shooter", "N m/rad", 1.0, 10.0, 150.0, log=True),
    _field("C1", "shooter", "N s/m", 1.0, 50.0, 800.0, log=True),
    _field("C2", "shooter", "N m s/rad", 1.0, 10.0, 150.0, log=True),
    _field("K3", "shooter", "N m/rad", 1.0, 10.0, 300.0, spatial=True, log=True),
    _field("C3", "shooter", "N m s/rad", 1.0, 5.0, 150.0, spatial=True, log=True),
    _field("e", "shooter", "mm", 1e3, -100.0, 150.0, spatial=True),
    Control("control", "aim control", "the shooter's delayed aim control: a preset fills the fields below",
            default="passive", choices=tuple(CONTROLS)),
    _field("tau_c", "aim control", "ms", 1e3, 50.0, 400.0, filled_by="control"),
    _field("Kp_theta", "aim control", "N m/rad", 1.0, 0.0, 600.0, filled_by="control"),
    _field("Kd_theta", "aim control", "N m s/rad", 1.0, 0.0, 50.0, filled_by="control"),
    _field("Tmax_theta", "aim control", "N m", 1.0, 1.0, 100.0, filled_by="control", log=True, infinite=True),
    _field("Kp_psi", "aim control", "N m/rad", 1.0, 0.0, 600.0, spatial=True, filled_by="control"),
    _field("Kd_psi", "aim control", "N m s/rad", 1.0, 0.0, 50.0, spatial=True, filled_by="control"),
    _field("Tmax_psi", "aim control", "N m", 1.0, 1.0, 100.0, spatial=True, filled_by="control", log=True,
           infinite=True),
    _field("MA", "weapon", "kg", 1.0, 2.0, 10.0),
    _field("Lm", "weapon", "m", 1.0, 0.2, 1.0),
    Control("device", "weapon", "muzzle device: a preset fills the fractions below", default="bare",
            choices=tuple(DEVICES)),
    _burst("eta", "device: axial efficiency on the jet", "", 1.0, 0.0, 1.0, group="weapon", filled_by="device"),
    _burst("kappa_v", "device: fraction of the jet thrown up", "", 1.0, -0.3, 0.3, group="weapon",
           filled_by="device"),
    _burst("kappa_h", "device: fraction of the jet thrown right", "", 1.0, -0.3, 0.3, group="weapon",
           filled_by="device", spatial=True),
    Control("cartridge", "ammunition", "cartridge: a preset fills the fields below (custom: the half-sine "
            "pulse of these numbers)", default="custom", choices=("custom",) + tuple(CARTRIDGES)),
    _burst("impulse", "recoil impulse per shot (a cartridge's in-bore share kept)", "N s", 1.0, 2.0, 20.0,
           filled_by="cartridge", log=True),
    _burst("barrel_time", "time from shot start to muzzle exit", "ms", 1e3, 0.2, 3.0, filled_by="cartridge",
           log=True),
    _burst("muzzle_velocity", "muzzle velocity", "m/s", 1.0, 300.0, 1200.0, filled_by="cartridge"),
    Control("rounds", "burst", "rounds", "", 1.0, 1.0, float(MAX_ROUNDS), BURST_DEFAULTS["rounds"], integer=True),
    _burst("rate_rpm", "cyclic rate (fire mode fixed; with the mechanism it emerges)", "rpm", 1.0, 300.0, 1200.0,
           group="burst"),
    # The operating group (docs/mechanism.md): it times the shots in modes automatic and semi.
    Control("mode", "mechanism", "fire mode: fixed (at the cyclic rate), or timed by the operating group",
            default="fixed", choices=FIRE_MODES),
    Control("buffer", "mechanism", "buffer: a preset fills the moving mass below", default="custom",
            choices=("custom",) + tuple(BUFFERS)),
    _mechanism("m_c", "moving mass: carrier group + buffer", "g", 1e3, 300.0, 700.0, filled_by="buffer"),
    _mechanism("k_s", "action spring rate", "N/m", 1.0, 200.0, 800.0),
    Control("gas", "mechanism", "gas system: with the impulse drive a preset fills the drive below; with a lower "
            "or an upper, the port's place and the tube", default="custom",
            choices=("custom",) + tuple(dict.fromkeys([*GAS_SYSTEMS, *GAS_PORTS]))),
    # Round two (docs/mechanism.md): the port drive, from the gun's geometry.
    Control("lower", "mechanism", "lower (port drive): buffer, spring, stroke and the loads on its path",
            default="custom", choices=("custom",) + tuple(LOWERS)),
    Control("upper", "mechanism", "upper (port drive): barrel length and gas system", default="custom",
            choices=("custom",) + tuple(UPPERS)),
    Control("suppressor", "mechanism", "suppressor (port drive): a longer blowdown", default="no",
            choices=("no", "yes")),
    _mechanism("J_c", "gas drive impulse on the carrier", "N s", 1.0, 1.0, 4.0, filled_by="gas"),
    _mechanism("pull_interval", "semi: time between trigger pulls", "ms", 1e3, 50.0, 500.0),
    Control("target", "target", "target", default="standing", choices=tuple(TARGETS) + ("rectangle", "ellipse")),
    Control("width", "target", "width (rectangle, ellipse)", "m", 1.0, 0.1, 2.0, 0.5, log=True),
    Control("height", "target", "height (rectangle, ellipse)", "m", 1.0, 0.1, 2.0, 1.0, log=True),
    Control("range_m", "target", "range", "m", 1.0, 10.0, 600.0, 100.0, log=True),
    Control("aim_sd_mrad", "target", "aim error per burst, sd per axis", "mrad", 1.0, 0.0, 5.0, 0.0),
    Control("dispersion_mrad", "target", "weapon dispersion per shot, sd", "mrad", 1.0, 0.0, 5.0, 1.0),
    Control("model", "model", "model", default="planar", choices=tuple(MODELS)),
    Control("method", "model", "integrator", default=SOLVER_DEFAULTS["method"], choices=METHODS),
)
CONTROL_BY_KEY: Dict[str, Control] = {c.key: c for c in CONTROLS_TABLE}
CONTROL_KEYS = tuple(CONTROL_BY_KEY)
PRESETS = ("control", "device", "cartridge")
DEFAULTS: Dict[str, Any] = {c.key: c.default for c in CONTROLS_TABLE}
_PARAM_KEYS = tuple(k for k in CONTROL_KEYS if k in SpatialParams.FIELDS)
_CARTRIDGE_KEYS = tuple(c.key for c in CONTROLS_TABLE if c.filled_by == "cartridge")
_DEVICE_KEYS = tuple(c.key for c in CONTROLS_TABLE if c.filled_by == "device")
#: The operating group's fields on the page.
_MECHANISM_KEYS = tuple(c.key for c in CONTROLS_TABLE if c.group == "mechanism" and c.choices is None)
_TARGET_SIZE_KEYS = ("width", "height")


@dataclass(frozen=True)
class Knob:
    """One value of a request besides the state (the population's size, the tornado's
    output): its default and range, or its choices. The page builds its inputs from these."""

    key: str
    label: str
    default: Any
    low: Optional[float] = None
    high: Optional[float] = None
    integer: bool = False
    choices: Optional[Tuple[str, ...]] = None

    def check(self, raw: Any) -> Any:
        if self.choices is not None:
            if raw not in self.choices:
                raise StateError(f"{self.label} must be one of the outputs listed, got {raw!r}", field=self.key)
            return raw
        if isinstance(raw, bool) or not isinstance(raw, (int, float)) or not math.isfinite(raw):
            raise StateError(f"{self.label} must be a finite number, got {raw!r}", field=self.key)
        if self.integer and raw != int(raw):
            raise StateError(f"{self.label} must be a whole number, got {raw!r}", field=self.key)
        assert self.low is not None and self.high is not None
        if not self.low <= raw <= self.high:
            raise StateError(f"{self.label} must be from {self.low:g} to {self.high:g}, got {raw:g}", field=self.key)
        return int(raw) if self.integer else float(raw)

    def as_dict(self) -> Dict[str, Any]:
        d = dict(self.__dict__)
        d["choices"] = list(self.choices) if self.choices else None
        return d


def _tornado_outputs() -> Tuple[str, ...]:
    from ..metrics.outputs import OUTPUTS

    return tuple(k for k, o in OUTPUTS.items() if not o.needs_engagement and not o.needs_target)


#: Each view's request keys besides ``state`` and ``page`` (one home: the server checks
#: them, the page builds its inputs from them).
REQUESTS: Dict[str, Tuple[Knob, ...]] = {
    "burst": (),
    "population": (Knob("population_n", "the population's shooters", 1000, 1, MAX_POPULATION, integer=True),
                   Knob("population_sd", "K1, K2, C1, C2 relative sd", 0.1, 0.0, 1.0)),
    "tornado": (Knob("tornado_output", "output", "climb_last", choices=_tornado_outputs()),
                Knob("tornado_points", "points per parameter", 5, 3, MAX_OAT_POINTS, integer=True)),
    "range_card": (),
    "scenario": (),
}


def request_values(view: str, payload: Mapping[str, Any]) -> Tuple[Dict[str, Any], Dict[str, Any]]:
    """The state and the view's own values of a request, each checked; an unknown key is
    refused (StateError with no field), not ignored."""
    knobs = {k.key: k for k in REQUESTS[view]}
    unknown = sorted(set(payload) - {"state", "page"} - set(knobs))
    if unknown:
        raise RequestError(f"unknown request keys {unknown}; this view takes {sorted({'state', 'page', *knobs})}")
    state = payload.get("state", {})
    if not isinstance(state, dict):
        raise RequestError("`state` must be an object of the controls' values")
    return state, {k: knob.check(payload.get(k, knob.default)) for k, knob in knobs.items()}


def _value(key: str, raw: Any) -> Any:
    """A control's value from the page, checked by type (its domain is the API's to check)."""
    c = CONTROL_BY_KEY[key]
    if c.choices is not None:
        if not isinstance(raw, str) or raw not in c.choices:
            raise StateError(f"must be one of {', '.join(c.choices)}, got {raw!r}", field=key)
        return raw
    if isinstance(raw, str):
        text = raw.strip().lower()
        if c.infinite and text in ("inf", "infinity"):
            return math.inf
        try:
            raw = float(text)
        except ValueError:
            raise StateError(f"{raw!r} is not a number", field=key) from None
    if isinstance(raw, bool) or not isinstance(raw, (int, float)):
        raise StateError(f"must be a number, got {raw!r}", field=key)
    if not (math.isfinite(raw) or (c.infinite and raw == math.inf)):
        raise StateError(f"must be a finite number{' (or inf: no limit)' if c.infinite else ''}, got {raw!r}",
                         field=key)
    if c.integer:
        if raw != int(raw) or not c.low <= raw <= c.high:  # type: ignore[operator]
            raise StateError(f"must be a whole number from {c.low:g} to {c.high:g}, got {raw:g}", field=key)
        return int(raw)
    return float(raw)


def parse(state: Mapping[str, Any]) -> Dict[str, Any]:
    """A page state checked by type: the presets (default where not given) and the fields
    given. Unknown controls, and yaw fields in the planar model, are refused."""
    if not isinstance(state, Mapping):
        raise StateError("the state must be an object of the controls' values")
    unknown = sorted(set(state) - set(CONTROL_KEYS))
    if unknown:
        raise StateError(f"unknown controls {unknown}")
    s = {k: _value(k, v) for k, v in state.items()}
    for k, c in CONTROL_BY_KEY.items():
        if c.choices is not None:
            s.setdefault(k, c.default)
    if s["model"] != "spatial":
        yaw = sorted(k for k in s if CONTROL_BY_KEY[k].spatial)
        if yaw:
            raise StateError(f"{yaw[0]} is a field of the spatial model; choose the spatial model to set it",
                             field=yaw[0])
    return s


def tables(state: Mapping[str, Any]) -> Dict[str, Dict[str, Any]]:
    """The scenario-file tables a state stands for (SI), before the presets' fields are
    resolved: [params] with the control preset, [burst] with the device, [ammunition]
    with the cartridge, [target], [solver] and the explorer's range and aim error."""
    s = parse(state)
    params: Dict[str, Any] = {"model": s["model"], "control": s["control"]}
    params.update({k: s[k] for k in _PARAM_KEYS if k in s})
    burst: Dict[str, Any] = {k: s.get(k, DEFAULTS[k]) for k in ("rounds", "rate_rpm")}
    burst["device"] = s["device"]
    burst.update({k: s[k] for k in _DEVICE_KEYS if k in s})
    _check_mode(s)
    if s["mode"] != "fixed":
        burst["mode"] = s["mode"]
    for preset in ("buffer", "gas", "lower", "upper"):
        if s[preset] != "custom":
            burst[preset] = s[preset]
    if s["suppressor"] == "yes":
        burst["suppressor"] = True
    burst.update({k: s[k] for k in _MECHANISM_KEYS if k in s})
    out: Dict[str, Dict[str, Any]] = {"params": params, "burst": burst}
    given_shots = {k: s[k] for k in _CARTRIDGE_KEYS if k in s}
    if s["cartridge"] == "custom":
        burst.update(given_shots)
    else:
        out["ammunition"] = {"cartridge": s["cartridge"]}
        out["cartridge_overrides"] = given_shots
    dispersion = s.get("dispersion_mrad", DEFAULTS["dispersion_mrad"])
    if s["target"] in TARGETS:
        out["target"] = {"name": s["target"], "dispersion_mrad": dispersion}
    else:
        out["target"] = {"shape": s["target"], "dispersion_mrad": dispersion,
                         **{k: s.get(k, DEFAULTS[k]) for k in _TARGET_SIZE_KEYS}}
    out["solver"] = {"method": s["method"]}
    out["explore"] = {k: s.get(k, DEFAULTS[k]) for k in ("range_m", "aim_sd_mrad")}
    return out


def _check_mode(s: Mapping[str, Any]) -> None:
    """The API's rule for a field that would be ignored, in the page's words: the operating
    group's controls act only in the fire modes automatic and semi (the page switches to
    automatic when one is moved), the cyclic rate only in mode fixed, the pull interval only
    in semi."""
    mode = s["mode"]
    group = ([k for k in ("buffer", "gas", "lower", "upper") if s[k] != "custom"]
             + ["suppressor"] * (s["suppressor"] == "yes") + [k for k in _MECHANISM_KEYS if k in s])
    port = [k for k in ("lower", "upper") if s[k] != "custom"] + ["suppressor"] * (s["suppressor"] == "yes")
    ignored = [k for k in ("J_c", "barrel_time", "muzzle_velocity") if k in s]
    if mode != "fixed" and port and ignored:
        raise StateError(f"the port drive ({', '.join(port)}) sets {', '.join(ignored)} from the upper's geometry "
                         "(the chamber's pressure, the bullet's time and velocity in the bore): choose custom there, "
                         "or leave them unset", field=ignored[0])
    if mode == "fixed" and group:
        raise StateError(f"the operating group times the shots only in the fire mode automatic or semi: choose one "
                         f"in `mode` for {', '.join(group)} to act (fixed fires at the cyclic rate, carrier locked)",
                         field=group[0])
    if mode != "fixed" and "rate_rpm" in s:
        raise StateError(f"in the fire mode {mode} the operating group times the shots and the rate emerges (the "
                         "headline's cyclic rate): choose the mode fixed to set `rate_rpm`", field="rate_rpm")
    if mode != "semi" and "pull_interval" in s:
        raise StateError(f"the pull interval times the trigger pulls of the fire mode semi only, not {mode}: choose "
                         "semi in `mode` to set it", field="pull_interval")


def _overrides(key: str, s: Mapping[str, Any]) -> bool:
    """Whether field ``key``, given, overrides a preset: one is chosen for it ("custom" is none)."""
    preset = CONTROL_BY_KEY[key].filled_by
    return preset is not None and s[preset] != "custom"


@dataclass(frozen=True)
class Built:
    """A state built into the API's objects, with what the page shows of it."""

    params: Any
    burst: Any
    target: Any
    method: str
    range_m: float
    aim_sd_mrad: float
    #: Every control's value as solved (SI; presets by name; "inf" for an infinite one).
    shown: Dict[str, Any]
    #: The fields the state gives that its preset would otherwise have set.
    overridden: Tuple[str, ...]


def build(state: Mapping[str, Any]) -> Built:
    """The shooter, burst and target of a state, built by the scenario file's own
    functions; a bad value raises StateError naming its control (the API error's field)."""
    from ..command import config
    from ..inputs.flight import ErrorBudget
    from ..util.validation import range_m as check_range

    t = tables(state)
    s = parse(state)
    try:
        params = config.params_from({"params": t["params"]}, {}, None)
        burst = config.burst_from({k: t[k] for k in ("burst", "ammunition") if k in t}, {}, {})
        over = dict(t.get("cartridge_overrides", {}))
        if "impulse" in over and burst.bore_impulse is not None:
            # A cartridge's impulse set by hand keeps the cartridge's in-bore share.
            over["bore_impulse"] = burst.bore_impulse * over["impulse"] / burst.impulse
        if over:
            burst = burst.replace(**over)
        target = config.target_from({"target": t["target"]}, {})
        assert target is not None  # a state always has a target (its default: standing)
        rng = check_range(t["explore"]["range_m"])
        aim = ErrorBudget(aim_sd_mrad=t["explore"]["aim_sd_mrad"]).aim_sd_mrad
    except StateError:
        raise
    except InputError as e:
        field = e.field if e.field in CONTROL_BY_KEY else None
        raise StateError(str(e), field=field) from None
    shown: Dict[str, Any] = {k: s[k] for k in CONTROL_KEYS if CONTROL_BY_KEY[k].choices is not None}
    for k in CONTROL_KEYS:
        c = CONTROL_BY_KEY[k]
        if c.choices is not None or (c.spatial and params.MODEL != "spatial"):
            continue
        if k in SpatialParams.FIELDS:
            v = getattr(params, k)
        elif k in ("rounds", "rate_rpm") + _DEVICE_KEYS + _CARTRIDGE_KEYS:
            v = getattr(burst, k)
        elif k in _MECHANISM_KEYS:  # the group as solved, or its defaults in mode fixed
            v = getattr(burst.group, k) if burst.group is not None else c.default
        elif k in _TARGET_SIZE_KEYS:
            v = getattr(target, k) if s["target"] not in TARGETS else s.get(k, DEFAULTS[k])
        elif k == "dispersion_mrad":
            v = target.dispersion_mrad
        else:
            v = {"range_m": rng, "aim_sd_mrad": aim}[k]
        shown[k] = _json_number(int(v) if c.integer else float(v))
    # A field overrides its preset where one is chosen ("custom" is none: the field is the value).
    overridden = tuple(k for k in CONTROL_KEYS if k in state and _overrides(k, s))
    return Built(params, burst, target, t["solver"]["method"], rng, aim, shown, overridden)


# ------------------------------------------------------------------ the views


def _group(points: np.ndarray) -> Dict[str, float]:
    from ..metrics.group import burst_group

    return burst_group(points[None])


def burst_view(state: Mapping[str, Any], work: Optional[Work] = None) -> Dict[str, Any]:
    """One burst: the curves, the track on the target, the group, the headline numbers
    and the controls as solved."""
    from ..solve.cycling import cycle_t_end
    from ..solve.simulation import default_t_end, simulate

    b = build(state)
    max_steps = Work.max_steps(1, b.burst, "rounds")
    span = cycle_t_end(b.burst) if b.burst.cycles else default_t_end(b.burst)
    t = np.linspace(0.0, span, CURVE_POINTS)
    res = simulate(b.params, b.burst, method=b.method, t_eval=t, max_steps=max_steps)
    if not res.success:
        raise StateError(f"the burst did not solve: {res.message}{over_budget([int(res.status)], max_steps)}")
    pts = res.impact_points(b.range_m)
    hits = res.hit_statistics(b.target, b.range_m, b.aim_sd_mrad)
    return {
        "curves": {"t_ms": (1e3 * res.t).tolist(), "recoil_mm": (1e3 * res.recoil).tolist(),
                   "pitch_mrad": (1e3 * res.pitch).tolist(),
                   "yaw_mrad": (1e3 * res.yaw).tolist() if res.model == "spatial" else None,
                   "force_N": res.shoulder_force.tolist(),
                   "shots_ms": (1e3 * res.muzzle_exit_times[:res.rounds_fired]).tolist()},
        "track": {"h": pts[:, 0].tolist(), "v": pts[:, 1].tolist(), "range_m": b.range_m,
                  "outline": _outline(b.target)},
        "group": _group(pts),
        "headline": {"climb_last_mrad": 1e3 * res.climb_last, "climb_max_mrad": 1e3 * res.climb_max,
                     "shot_spread_mrad": 1e3 * res.shot_spread,
                     "peak_shoulder_force_N": float(res.peak_shoulder_force),
                     "free_recoil_velocity_m_s": float(res.free_recoil_velocity),
                     "free_recoil_energy_J": float(res.free_recoil_energy),
                     "p_first": hits["first"], "p_any": hits["any"], "expected_hits": hits["expected"],
                     # What the probabilities are of: the target, its range, the shots' scatter.
                     "hit_context": f"{b.target.describe()}; at {b.range_m:g} m; aim error "
                                    f"{b.aim_sd_mrad:g} mrad per burst, shared by its shots",
                     "rounds": b.burst.rounds, "rounds_fired": res.rounds_fired,
                     # The rate the shots came at: the burst's, or the mechanism's (and how it ended).
                     "rate_rpm": float(res.cycle.cyclic_rate[0]) if res.cycle is not None else b.burst.rate_rpm,
                     "mode": b.burst.mode,
                     "outcome": res.cycle.outcome_names[0] if res.cycle is not None else "complete"},
        "model": res.model, "status": res.status.name.lower(), "shown": b.shown, "overridden": list(b.overridden),
    }


def _outline(target: Any) -> Dict[str, Any]:
    if target.shape == "ellipse":
        return {"ellipse": [target.center_h, target.center_v, target.width, target.height]}
    return {"rects": target.rectangles().tolist()}


def population_rows(b: Built, n: int, rel_sd: float, seed: int = 1) -> Dict[str, np.ndarray]:
    """A population cloud's shooters: K1, K2, C1, C2 lognormal of relative sd ``rel_sd``
    (mean the state's), ``n`` of each, from ``seed``."""
    rng = np.random.default_rng(seed)
    sigma = math.sqrt(math.log1p(rel_sd ** 2))
    return {k: getattr(b.params, k) * rng.lognormal(-0.5 * sigma ** 2, sigma, n) for k in ("K1", "K2", "C1", "C2")}


def population_view(state: Mapping[str, Any], n: int, rel_sd: float, seed: int = 1,
                    work: Optional[Work] = None) -> Dict[str, Any]:
    """A population cloud: ``n`` shooters with K1, K2, C1, C2 lognormal of relative sd
    ``rel_sd`` about the state's; every shot's impact at the range. Solved in chunks,
    cancelled between them when ``work`` is."""
    from ..solve.simulation import simulate_batch

    work = work or no_work()
    n = REQUESTS["population"][0].check(n)
    rel_sd = REQUESTS["population"][1].check(rel_sd)
    b = build(state)
    max_steps = Work.max_steps(n, b.burst, "population_n")
    draws = population_rows(b, n, rel_sd, seed)
    pts, status = [], []
    for lo in range(0, n, CANCEL_CHUNK):
        work.check()
        part = {k: v[lo:lo + CANCEL_CHUNK] for k, v in draws.items()}
        batch = simulate_batch(part, b.burst, base=b.params, method=b.method, check_plausible=False,
                               max_steps=max_steps)
        pts.append(batch.impact_points(b.range_m)[batch.success])
        status.append(batch.status)
    work.check()
    ok = np.concatenate(pts)
    return {"h": ok[..., 0].ravel().tolist(), "v": ok[..., 1].ravel().tolist(), "n": int(n), "solved": len(ok),
            "note": over_budget(np.concatenate(status), max_steps).lstrip("; "),
            "mpi": ok.reshape(-1, 2).mean(axis=0).tolist() if len(ok) else [0.0, 0.0], "model": b.params.MODEL}


def tornado_view(state: Mapping[str, Any], output: str, points: int = 5,
                 work: Optional[Work] = None) -> Dict[str, Any]:
    """The OAT tornado of ``output`` over K1, K2, C1, C2 at +-50 %."""
    from ..analyses.sensitivity import oat
    from ..metrics.outputs import OUTPUTS

    work = work or no_work()
    output = REQUESTS["tornado"][0].check(output)
    points = REQUESTS["tornado"][1].check(points)
    b = build(state)
    if OUTPUTS[output].spatial and b.params.MODEL != "spatial":
        raise StateError(f"{output} needs the spatial model", field="tornado_output")
    if OUTPUTS[output].needs_cycle and not b.burst.cycles:
        raise StateError(f"{output} is what the operating group does: choose the fire mode automatic or semi in "
                         "`mode` (the mode fixed has no cycle)", field="tornado_output")
    names = ("K1", "K2", "C1", "C2")
    max_steps = Work.max_steps(len(names) * points, b.burst, "rounds")
    o = OUTPUTS[output]
    rows: List[Dict[str, Any]] = []
    base = math.nan
    for name in names:  # one parameter a solve, so that a cancelled request stops between them
        work.check()
        res = oat(b.params, b.burst, names=(name,), points=points, objective=output, range_m=b.range_m,
                  target=b.target, progress=False, method=b.method, max_steps=max_steps)
        curve = np.asarray(res.curves[name], dtype=float) * o.display_scale
        base = float(o.display_scale * res.base_objective)
        finite = curve[np.isfinite(curve)]
        lo, hi = (float(finite.min()), float(finite.max())) if finite.size else (None, None)
        rows.append({"name": name, "low": lo, "high": hi, "failed": int(curve.size - finite.size),
                     "spread": None if lo is None or hi is None else hi - lo})
    rows.sort(key=lambda r: -1.0 if r["spread"] is None else -r["spread"])
    return {"output": output, "label": o.label, "unit": o.display_unit, "base": base if math.isfinite(base) else None,
            "rows": rows}


def range_card_view(state: Mapping[str, Any], work: Optional[Work] = None) -> Dict[str, Any]:
    """The range card of the state's shooter (needs the ballistics extra): P(hit) from 25
    to 600 m with the state's aim error and dispersion."""
    try:
        import py_ballisticcalc  # noqa: F401
    except ImportError:
        from ..util.extras import install_hint

        raise StateError(f"the range card needs the ballistics extra: {install_hint('ballistics')}") from None
    from ..analyses.range_card import range_card
    from ..inputs.flight import ErrorBudget

    b = build(state)
    max_steps = Work.max_steps(1, b.burst, "rounds")
    card = range_card(b.params, b.burst, ranges="25:600:25", target=b.target,
                      budget=ErrorBudget(aim_sd_mrad=b.aim_sd_mrad), method=b.method, max_steps=max_steps)
    c = card.columns
    return {"range_m": c["range_m"].tolist(), "first": c["first"].tolist(), "any": c["any"].tolist(),
            "expected": c["expected"].tolist(), "rounds": card.rounds, "aim_sd_mrad": b.aim_sd_mrad,
            "dispersion_mrad": b.target.dispersion_mrad}


# ------------------------------------------------------------------ the export


def scenario_tables(b: Built) -> Dict[str, Dict[str, Any]]:
    """The scenario file of a built state: the resolved parameters, shots and target, and
    [simulate] with the range and the aim error, so that ``simulate --config`` solves the
    same burst and reports the same hit probabilities."""
    from ..command.config import burst_table

    return {
        "params": {"model": b.params.MODEL, **b.params.as_dict()},
        "burst": burst_table(b.burst),
        "solver": {"method": b.method},
        "target": b.target.as_dict(),
        "simulate": {"range_m": b.range_m, "aim_sd_mrad": b.aim_sd_mrad},
    }


def scenario_toml(state: Mapping[str, Any], work: Optional[Work] = None) -> str:
    """The state as a scenario file: ``shoulderfire simulate --config FILE`` solves the
    same burst (the resolved parameters, shots and target, the range and the aim error)."""
    from ..command.config import toml_value

    lines: List[str] = ["# shoulderfire explore: the state of the page; `shoulderfire simulate --config THIS` "
                        "solves it again"]
    for name, values in scenario_tables(build(state)).items():
        lines.append(f"\n[{name}]")
        lines += [f"{k} = {toml_value(v)}" for k, v in values.items() if v is not None]
    return "\n".join(lines) + "\n"


def schema() -> Dict[str, Any]:
    """What the page needs to draw its controls and its requests' inputs: the controls, the
    presets, each view's request values with their defaults and ranges, and the caps."""
    from ..metrics.outputs import OUTPUTS

    outputs = [{"name": k, "label": OUTPUTS[k].label, "spatial": OUTPUTS[k].spatial} for k in _tornado_outputs()]
    return {"controls": [c.as_dict() for c in CONTROLS_TABLE], "outputs": outputs,
            "requests": {view: [k.as_dict() for k in knobs] for view, knobs in REQUESTS.items()},
            "caps": {"rounds": MAX_ROUNDS, "population": MAX_POPULATION, "oat_points": MAX_OAT_POINTS,
                     "step_budget": STEP_BUDGET}}


#: The views by name: what the server routes, with the request values each takes.
VIEWS: Dict[str, Callable[..., Any]] = {
    "burst": lambda st, kv, work: burst_view(st, work),
    "population": lambda st, kv, work: population_view(st, kv["population_n"], kv["population_sd"], work=work),
    "tornado": lambda st, kv, work: tornado_view(st, kv["tornado_output"], kv["tornado_points"], work=work),
    "range_card": lambda st, kv, work: range_card_view(st, work),
    "scenario": lambda st, kv, work: scenario_toml(st, work),
}


#: One computation at a time: the warnings are caught per request (the filters are
#: process-wide), and two solves would only share the same cores.
_COMPUTE = threading.Lock()


#: API fields that have no control of their own, and the control that moves them (the
#: battery condition k_s s_pre > m_c g sin(theta0) is met by the page's spring rate).
_CONTROL_OF = {"s_pre": "k_s", "bore_impulse": "impulse", "t_end": "rounds", "max_steps": "rounds"}
#: The control a view's own refusals name when the API names none.
_VIEW_CONTROL = {"burst": "rounds", "population": "population_n", "tornado": "tornado_output",
                 "range_card": "rounds", "scenario": None}


def control_of(field: Optional[str], view: str) -> Optional[str]:
    """The page's control (or request value) for an API error's ``field``: itself, the control
    that moves it, else the view's own (so that every refusal lands beside a control)."""
    knobs = {k.key for k in REQUESTS.get(view, ())}
    if field in CONTROL_BY_KEY or field in knobs:
        return field
    if field is not None and field in _CONTROL_OF:
        return _CONTROL_OF[field]
    return _VIEW_CONTROL.get(view)


def answer(view: str, payload: Mapping[str, Any], work: Optional[Work] = None) -> Any:
    """A view's answer to a request body (already parsed JSON). The warnings the API gave
    on the way (an implausible parameter, a quadrature's error bound) come with a dict
    answer as ``warnings``, for the page to show: nothing is silenced."""
    st, kv = request_values(view, payload)
    with _COMPUTE, warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            out = VIEWS[view](st, kv, work or no_work())
        except StateError:
            raise
        except InputError as e:  # a value the core refuses (m_c past MA, a negative spring): an answer
            raise StateError(str(e), field=control_of(e.field, view)) from None
    notes = list(dict.fromkeys(str(w.message) for w in caught))
    if isinstance(out, dict) and notes:
        out["warnings"] = notes
    return out


__all__: Sequence[str] = ("CONTROLS_TABLE", "REQUESTS", "StateError", "RequestError", "Cancelled", "build",
                          "burst_view", "population_view", "tornado_view", "range_card_view", "scenario_toml",
                          "schema", "answer")
