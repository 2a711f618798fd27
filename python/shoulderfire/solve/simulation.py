"""Solving the model: one trajectory (`simulate`) or many in parallel (`simulate_batch`)."""
from __future__ import annotations

import functools
import math
from typing import Any, Dict, Mapping, Optional, Sequence, Tuple, Union

import numpy as np

from .. import _core
from ..inputs.burst import BURST_VALUE_FIELDS, ROW_FIELDS, Burst, default_burst
from ..inputs.mechanism import GROUP_VARIABLES
from ..inputs.params import MODELS, Params, SpatialParams, model_params
from ..metrics import schema
from ..util import plausible
from ..util.errors import InputError, InputTypeError
from ..util.validation import check_human, choice, did_you_mean, float_array, integer, real
from ..util.validation import threads as check_threads
from .cycling import check_cycle_t_end, cycle_t_end, group_matrix, solve_cycles
from .results import LOAD_FIELDS, BatchResult, SimulationResult, Status, free_recoil, shoulder_force

__all__ = ["GRAVITY_MODES", "LOAD_FIELDS", "METHODS", "SOLVER_DEFAULTS", "BatchResult", "SimulationResult", "Status",
           "default_t_end", "free_recoil", "params_matrix", "shoulder_force", "simulate", "simulate_batch"]

#: The gravity modes (docs/model.md, "Gravity modes"), from the core's one list.
GRAVITY_MODES = tuple(_core.GRAVITY_MODES)
#: The integrators: Dormand-Prince 5(4) (Hairer's DOPRI5) and 8(5,3) (DOP853), from the core.
METHODS = tuple(_core.METHODS)
#: The solver's defaults (rtol, atol, max_steps, gravity, method; t_end follows the burst),
#: from the core.
SOLVER_DEFAULTS: Dict[str, Any] = dict(_core.SOLVER_DEFAULTS)
DEFAULT_MAX_STEPS: int = SOLVER_DEFAULTS["max_steps"]


def default_t_end(burst: Burst, rate_rpm: Any = None) -> float:
    """The end time that follows the burst (s): rounds x the shot period 60 / rate_rpm,
    one period past the last shot's start (for per-row rates, the slowest row's). The
    paper's 3 rounds at 600 rpm give its 0.3 s. Rates that are not finite and > 0 are
    left out (the core refuses those rows, naming them)."""
    rate = burst.rate_rpm if rate_rpm is None else rate_rpm
    if type(rate) is float and 0.0 < rate < math.inf:  # one burst's rate: no arrays (a single call's cost)
        return _core.t_end_after(burst.rounds, rate)
    rates = np.asarray(rate, dtype=np.float64)
    valid = rates[np.isfinite(rates) & (rates > 0)]
    return _core.t_end_after(burst.rounds, float(valid.min() if valid.size else burst.rate_rpm))


def _solver_options(t_end: Any, rtol: Any, atol: Any, gravity: Any, max_steps: Any, method: Any,
                    burst: Burst, rate_rpm: Any = None) -> _core.SolverOptions:
    """The core's options object; ``t_end`` None follows ``burst``. Python checks the types
    (a finite real number, an integer, one of the core's names), naming the argument; the
    reals' domains (t_end, rtol and atol > 0, the tolerances' upper bounds) are the core's,
    checked once there. The one place the solver options are put together: a new option
    is a keyword here and in the two signatures."""
    if t_end is None:
        t_end = default_t_end(burst, rate_rpm)
    key = (t_end, rtol, atol, gravity, max_steps, method)
    if all(type(v) in (float, int, str) for v in key):  # a loop's calls share one checked options object
        return _options_of(key)
    return _options_of.__wrapped__(key)


@functools.lru_cache(maxsize=64, typed=True)  # typed: 100000.0 is no max_steps, even after 100000
def _options_of(key: Tuple[Any, ...]) -> _core.SolverOptions:
    """The checked options of ``key`` (t_end, rtol, atol, gravity, max_steps, method);
    cached for plain values, whose checks and domain (the core's) give the same answer
    every time (an error is raised, never cached)."""
    t_end, rtol, atol, gravity, max_steps, method = key
    return _core.SolverOptions(t_end=real("t_end", t_end), rtol=real("rtol", rtol), atol=real("atol", atol),
                               max_steps=integer("max_steps", max_steps),
                               gravity=choice("gravity", gravity, GRAVITY_MODES),
                               method=choice("method", method, METHODS))


def _t_eval_array(t_eval: Any) -> Optional[np.ndarray]:
    return None if t_eval is None else float_array("t_eval", t_eval, 1)


def simulate(params: Optional[Params] = None, burst: Optional[Burst] = None, *, t_end: Optional[float] = None,
             t_eval: Any = None, rtol: float = SOLVER_DEFAULTS["rtol"], atol: float = SOLVER_DEFAULTS["atol"],
             gravity: str = SOLVER_DEFAULTS["gravity"], max_steps: int = DEFAULT_MAX_STEPS,
             model: Optional[str] = None, method: str = SOLVER_DEFAULTS["method"]) -> SimulationResult:
    """Simulate one burst fired from the shoulder.

    Parameters
    ----------
    params : Params or SpatialParams, optional
        Shooter and weapon parameters (SI); the model's defaults (Table 1) by default.
    burst : Burst, optional
        The shots; 3 rounds of 6 N s half-sine pulses at 600 rpm by default. A burst
        whose operating group (``Burst.group``, docs/mechanism.md) is in mode
        ``"automatic"`` or ``"semi"`` lets the mechanism time the shots: ``y`` gains the
        carrier's s (m) and s_dot (m/s) and ``cycle`` says what it did. A ``t_end``
        given is honoured (it must reach the first shot's muzzle exit); by default the
        solve ends once the burst is decided (past the last shot's pulse plus one nominal
        period, within room for every round at 300 rpm), and ``t_end`` reports that end.
        A round counts as fired once its bullet has left the muzzle within the solve.
        ``t_eval`` defaults to a 0.1 ms grid.
    model : {"planar", "spatial"}, optional
        The model to solve; by default the model of ``params`` (planar for a
        :class:`Params`). ``"spatial"`` adds the torso yaw (docs/model.md); a planar
        ``params`` then takes the yaw fields' defaults.
    t_end : float, optional
        End of the simulation (s); must reach the last shot's muzzle exit. By default
        it follows the burst: rounds x 60 / rate_rpm (0.3 s for the paper's 3 rounds
        at 600 rpm), one shot period past the last shot's start.
    t_eval : array_like, optional
        Sorted times in [0, t_end] (s) at which to report the state (dense output;
        the steps are not shortened). By default every accepted step is reported.
    rtol, atol : float
        Relative and absolute tolerances of the error control (> 0).
    gravity : {"compensated", "raw", "off"}
        ``compensated``: a muscle preload makes the aim a static equilibrium;
        ``raw``: the paper's potential as printed (the weapon sags); ``off``: g = 0.
    max_steps : int
        Limit on attempted steps over the whole solve.
    method : {"dopri5", "dop853"}
        The integrator: Dormand-Prince 5(4) (Hairer's DOPRI5, the default) or the
        8th-order DOP853, which needs fewer right-hand-side evaluations from about
        rtol 1e-7 down (docs/performance.md, work-precision). Both run in the same
        engine, with the same stops, dense output and bit-reproducibility.

    Returns
    -------
    SimulationResult

    Raises
    ------
    shoulderfire.InputError
        A bad option, or ``t_end`` before the last shot's muzzle exit.
    """
    params = model_params(params, model)
    burst = default_burst() if burst is None else burst
    if not isinstance(burst, Burst):
        raise InputTypeError(f"`burst` must be a Burst, got {type(burst).__name__}")
    _check_yaw_inputs(params.MODEL, burst.kappa_h)
    if burst.cycles:
        return _simulate_cycling(params, burst, t_end, t_eval, (rtol, atol, gravity, max_steps, method))
    options = _solver_options(t_end, rtol, atol, gravity, max_steps, method, burst)
    plausible.check({"t_end": options.t_end}, stacklevel=3)
    plausible.check_free_recoil(burst.impulse, params.MA)
    unstable = bool(_unstable_rows(params, 1)[0])
    out = _core.simulate_one(params._row, burst._core, options, _t_eval_array(t_eval), params.MODEL)
    fields, flagged = _one_solve_fields(out, params.MODEL, unstable)
    fields.update(t=out["t"], y=out["y"].T, message=Status.CLOSED_LOOP_UNSTABLE.message if flagged else out["message"],
                  params=params, burst=burst, gravity=gravity, t_end=options.t_end, method=method)
    return SimulationResult.of_fields(fields)


def _one_solve_fields(out: Mapping[str, Any], model: str, unstable: bool) -> Tuple[Dict[str, Any], bool]:
    """The engine fields of one solve, its status a :class:`Status`, and whether it was
    flagged: a solve whose delayed aim loop is unstable (linearised) and that the core
    called a success is marked CLOSED_LOOP_UNSTABLE and blanked."""
    fields = schema.one_solve(out, model)
    fields["status"] = Status(fields["status"])
    flagged = unstable and fields["status"] == Status.SUCCESS
    if flagged:
        fields["status"] = Status.CLOSED_LOOP_UNSTABLE
        schema.mark_failed(fields, True, model)
    return fields, flagged


def _simulate_cycling(params: Params, burst: Burst, t_end: Any, t_eval: Any, solver: tuple) -> SimulationResult:
    """:func:`simulate` with the operating group timing the shots: one row of the core's
    cycling batch, its samples as the trajectory (cut where the solve ended)."""
    rtol, atol, gravity, max_steps, method = solver
    group = burst.group
    assert group is not None
    early_end = t_end is None  # the default ends once the burst is decided; a given t_end is honoured
    t_end = cycle_t_end(burst) if early_end else check_cycle_t_end(burst, t_end)
    options = _solver_options(t_end, rtol, atol, gravity, max_steps, method, burst)
    plausible.check_free_recoil(burst.impulse, params.MA)
    t_arr = _t_eval_array(t_eval)
    if t_arr is None:
        t_arr = np.linspace(0.0, options.t_end, int(round(options.t_end / 1e-4)) + 1)
    out, cycle = solve_cycles(params._row[None, :], params.MODEL, burst, None, group.row[None, :], options, t_arr,
                              None, 0, early_end=early_end)
    # After the core has validated the group: a value it refuses is an error, not a warning.
    group.check_plausible(stacklevel=4)
    if not early_end:
        plausible.check({"t_end": options.t_end}, stacklevel=4)
    unstable = bool(_unstable_rows(params, 1)[0])
    row = {k: v[0] for k, v in out.items() if k in schema.RESULTS}  # the batch's one row: numbers as Python's
    fields, flagged = _one_solve_fields({k: v.item() if np.ndim(v) == 0 else v for k, v in row.items()},
                                        params.MODEL, unstable)
    if flagged:
        cycle = cycle.blanked(np.ones(1, dtype=bool))
    solved = fields["status"] == Status.SUCCESS
    keep = t_arr <= fields["t_reached"] if solved else np.ones(t_arr.shape, bool)
    # No samples asked for (an empty t_eval): the core returns none; the state's rows stay.
    n_state = len(params.STATE) + 2 + (group.port is not None)
    y = out["samples"][0][keep].T if "samples" in out else np.empty((n_state, 0))
    # The end of the solve: the default's, where the burst was decided; a given t_end as given.
    end = float(fields["t_reached"]) if early_end and solved else options.t_end
    return SimulationResult(t=t_arr[keep], y=y, message=fields["status"].message, params=params, burst=burst,
                            gravity=gravity, t_end=end, method=method, cycle=cycle, **fields)


def _axial_impulses(template: Burst, rows: Optional[np.ndarray]) -> Any:
    """Each row's impulse along the bore per shot (N s; :attr:`Burst.axial_impulse`): a
    brake takes ``eta`` of the jet's share. The jet's share of a pulse depends on its shape,
    duration and barrel time only, so it is computed once per distinct pair of those."""
    if rows is None:
        return template.axial_impulse
    col = {f: rows[:, ROW_FIELDS.index(f)] for f in ("impulse", "eta", "duration", "barrel_time")}
    if not np.any(col["eta"] != 0.0):
        return col["impulse"]
    pairs, inverse = np.unique(np.stack([col["duration"], col["barrel_time"]], axis=1), axis=0, return_inverse=True)
    pulses = (template.replace(duration=d, barrel_time=b, eta=0.0) for d, b in pairs)
    share = np.array([pulse.jet_impulse / pulse.impulse for pulse in pulses])
    return col["impulse"] * (1.0 - col["eta"] * share[inverse.ravel()])


def _check_yaw_inputs(model: str, kappa_h: Any) -> None:
    """An input that acts only on the yaw is refused in the planar model, which has no yaw
    to act on (it would be ignored): today the device's sideways jet ``kappa_h``."""
    if model != "spatial" and (kappa_h != 0.0 if type(kappa_h) is float else np.any(np.asarray(kappa_h) != 0.0)):
        raise InputError("`kappa_h` (the device's jet thrown right) acts on the yaw, which the planar model does "
                         "not have: solve with model=\"spatial\" (--model spatial), or leave kappa_h at 0",
                         field="kappa_h")


_STABLE = np.zeros(1, dtype=bool)


def _unstable_rows(params: Any, n: int) -> np.ndarray:
    """Rows whose delayed aim loop is unstable, linearised (``models.aim_loop.unstable_loop``),
    with a warning before they are solved: their status will be CLOSED_LOOP_UNSTABLE
    however the solve goes, since a growing oscillation may stay under the core's 1 rad
    guard for the whole burst. ``params``: a Params or an (n, P) matrix of the model's rows."""
    if isinstance(params, Params):
        if not (params.Kp_theta or params.Kd_theta or getattr(params, "Kp_psi", 0.0) or getattr(params, "Kd_psi", 0.0)):
            return _STABLE  # a passive shooter (the default): decided at no cost
    import types
    import warnings

    from ..models.aim_loop import unstable_loop

    cols: Any
    if isinstance(params, Params):
        cols = params
    else:
        model, mat = params
        cols = types.SimpleNamespace(MODEL=model, **{f: mat[:, j] for j, f in enumerate(MODELS[model].FIELDS)})
    bad = np.broadcast_to(unstable_loop(cols), (n,))
    if bad.any():
        warnings.warn(f"the shooter's delayed aim loop is unstable for {int(bad.sum())} of {n} row(s): its "
                      "linearised characteristic equation has roots in the right half-plane (the gains are too "
                      "high for the delay tau_c); those solves end with status CLOSED_LOOP_UNSTABLE "
                      "(docs/control.md)", plausible.ParameterWarning, stacklevel=4)
    return bad


ParamsInput = Union[Params, Sequence[Params], Mapping[str, Any], np.ndarray]


def _batch_model(params: ParamsInput, base: Optional[Params], model: Optional[str]) -> Params:
    """The base parameters of a batch, of the class of the model solved: ``model`` if
    given, else the model of ``base``, of ``params`` (a Params or a sequence of them),
    else planar."""
    if base is not None and not isinstance(base, Params):
        raise InputTypeError(f"`base` must be a Params, got {type(base).__name__}")
    if model is None and base is None:
        first = params[0] if isinstance(params, Sequence) and not isinstance(params, (str, bytes)) \
            and len(params) > 0 else params
        if isinstance(first, SpatialParams):
            model = "spatial"
    return model_params(base, model)


def params_matrix(params: ParamsInput, base: Optional[Params] = None, model: Optional[str] = None) -> np.ndarray:
    """Normalise any accepted batch parameter input to an (N, P) float64 matrix of
    the model's fields (``type(base).FIELDS``: 15 planar, 20 spatial).

    Accepted: a ``Params`` (N = 1); a sequence of ``Params``; a mapping from field
    names to equal-length 1-D arrays (other fields from ``base``, the model's defaults
    by default); a table with named columns (a pandas DataFrame or a numpy structured
    array), read by name and holding every field; an (N, P) array with columns in
    ``FIELDS`` order. Planar ``Params`` for the spatial model take the yaw defaults.
    """
    base = _batch_model(params, base, model)
    cls = type(base)
    fields = cls.FIELDS
    if isinstance(params, Params):
        return model_params(params, cls.MODEL).to_array()[None, :]
    names = _column_names(params)
    if names is not None:
        # A named table is read by name, never by position; it must name every field
        # (a mapping is the way to vary a few and take the rest from `base`).
        cls._check_names(dict.fromkeys(names))
        missing = [f for f in fields if f not in names]
        if missing:
            raise InputError(f"`params` has named columns but lacks {missing}; give every field, or pass a "
                             "mapping such as {name: column} to take the others from `base`")
        params = {k: params[k] for k in names}
    if isinstance(params, Mapping):
        cls._check_names(params)
        cols = {k: float_array(f"params[{k!r}]", v, 1) for k, v in params.items()}
        check_human(cols, stacklevel=4)
        lengths = {k: v.shape[0] for k, v in cols.items()}
        if len(set(lengths.values())) > 1:
            raise InputError(f"the arrays in `params` need equal lengths, got {lengths}")
        n = next(iter(lengths.values()), 1)
        mat = np.tile(base.to_array(), (n, 1))
        for k, v in cols.items():
            mat[:, fields.index(k)] = v
        return mat
    if isinstance(params, Sequence) and not isinstance(params, (str, bytes)) and len(params) > 0 \
            and all(isinstance(p, Params) for p in params):
        return np.array([model_params(p, cls.MODEL).to_array() for p in params], dtype=np.float64)
    mat = float_array("params", params, 2)
    if mat.shape[1] == len(fields):
        check_human({n: mat[:, fields.index(n)] for n in ("K2", "C2")}, stacklevel=4)
    if mat.shape[1] != len(fields):
        other = [m for m, c in MODELS.items() if len(c.FIELDS) == mat.shape[1] and m != cls.MODEL]
        hint = f" (that is the {other[0]} model's column count: pass model={other[0]!r})" if other else ""
        raise InputError(f"`params` needs {len(fields)} columns for the {cls.MODEL} model, in the order "
                         f"{list(fields)}, got shape {mat.shape}{hint}")
    return mat


def _column_names(obj: Any) -> Optional[list]:
    """The column names of a named table (DataFrame, structured array), else None."""
    if isinstance(obj, np.ndarray):
        return list(obj.dtype.names) if obj.dtype.names else None
    columns = getattr(obj, "columns", None)
    if columns is not None and not isinstance(obj, Mapping) and hasattr(obj, "__getitem__"):
        return [str(c) for c in columns]
    return None


def _solve_rows(mat: np.ndarray, model: str, template: Burst, rows: Optional[np.ndarray], group_values: Any,
                options: Any, t_eval: Optional[np.ndarray], threads: Optional[int], row_offset: int) -> tuple:
    """The core's solve of a batch: the lane engine's for fixed-rate shots, the cycling one
    where the burst's operating group times them (with its ``CycleOutputs``, else None)."""
    if not template.cycles:
        return _core.simulate_batch(mat, template._core, rows, options, t_eval, threads, row_offset, model), None
    carriers = group_matrix(template.group, group_values, mat.shape[0])
    return solve_cycles(mat, model, template, rows, carriers, options, t_eval, threads, row_offset,
                        group_values=group_values)


def _flag_unstable(fields: Dict[str, Any], cycle: Any, unstable: np.ndarray, model: str) -> Any:
    """Mark a batch's solved rows whose delayed aim loop is unstable CLOSED_LOOP_UNSTABLE and
    blank them (their cycle too: no rounds, no rate); the cycle outputs, as blanked."""
    if not unstable.any():
        return cycle
    flagged = unstable & (fields["status"] == int(Status.SUCCESS))
    fields["status"] = np.where(flagged, np.asarray(int(Status.CLOSED_LOOP_UNSTABLE),
                                                    dtype=fields["status"].dtype), fields["status"])
    schema.mark_failed(fields, flagged, model)
    return None if cycle is None else cycle.blanked(flagged)


def _check_batch_plausible(model: str, mat: np.ndarray, template: Burst, rows: Optional[np.ndarray],
                           group_values: Any, t_end: float, v_free: Any) -> None:
    """Warn (ParameterWarning) about a batch's values outside their plausible ranges: the
    end, the parameter rows, the per-row burst values, the operating group's fields (its
    per-row columns and the template's others) and the free-recoil velocity."""
    level = 4
    plausible.check({"t_end": t_end}, stacklevel=level)
    if template.group is not None and template.cycles:
        columns = dict(group_values or {})
        plausible.check({k: np.asarray(v, dtype=np.float64) for k, v in columns.items()}, stacklevel=level)
        template.group.check_plausible(skip=tuple(columns), stacklevel=level + 1)
    plausible.check({n: mat[:, j] for j, n in enumerate(MODELS[model].FIELDS)}, stacklevel=level)
    if rows is not None:
        plausible.check({n: rows[:, j] for j, n in enumerate(ROW_FIELDS)}, stacklevel=level)
    plausible.check({"free_recoil_velocity": v_free}, stacklevel=level)


def _split_group_values(burst: Any, values: Any) -> tuple:
    """``burst_values`` split into the burst's per-row fields and the operating group's; the
    group's need a burst whose operating group times the shots."""
    if values is None or not isinstance(values, Mapping):
        return values, None
    group = {k: v for k, v in values.items() if k in GROUP_VARIABLES}
    if not group:
        return values, None
    first = burst if isinstance(burst, Burst) else next(iter(burst), None)
    if not (isinstance(first, Burst) and first.cycles):
        raise InputError(f"`burst_values` {sorted(group)} vary the operating group: give a Burst whose `group` is "
                         "an OperatingGroup in mode automatic or semi (Burst(group=OperatingGroup()))")
    return {k: v for k, v in values.items() if k not in GROUP_VARIABLES}, group


def _burst_rows(burst: Union[Burst, Sequence[Burst]], burst_values: Optional[Mapping[str, Any]],
                n: int, row_offset: int = 0) -> tuple:
    """Return (template burst, per-row (N, 4) matrix or None)."""
    if isinstance(burst, Burst):
        template, rows = burst, None
    else:
        if isinstance(burst, (str, bytes)) or not isinstance(burst, Sequence):
            raise InputTypeError(f"`burst` must be a Burst or a sequence of {n} Bursts, got {type(burst).__name__}")
        bursts = list(burst)
        if len(bursts) != n or not all(isinstance(b, Burst) for b in bursts):
            raise InputError(f"`burst` must be a Burst or a sequence of {n} Bursts (one per row)")
        template = bursts[0]
        for i, b in enumerate(bursts):
            if (b.shape, b.rounds, b.table, b.group) != (template.shape, template.rounds, template.table,
                                                         template.group):
                raise InputError(f"burst row {i + row_offset}: every Burst of a batch needs the same shape, rounds, "
                                 "table and operating group (vary the group's fields with `burst_values`)")
        rows = np.array([b.row_values() for b in bursts], dtype=np.float64).reshape(n, len(ROW_FIELDS))
    if burst_values is not None and not isinstance(burst_values, Mapping) and _column_names(burst_values) is None:
        raise InputTypeError(f"`burst_values` must be a mapping of field -> per-row values, got "
                             f"{type(burst_values).__name__}")
    if burst_values is not None and len(burst_values):
        unknown = sorted(set(map(str, burst_values)) - set(ROW_FIELDS))
        if unknown:
            hint = did_you_mean(unknown[0], list(BURST_VALUE_FIELDS))
            raise InputError(f"`burst_values` keys {unknown} cannot vary per row{hint}; use the burst's "
                             f"{list(ROW_FIELDS)}, or with a burst whose operating group times the shots the "
                             f"group's {list(GROUP_VARIABLES)}", field=unknown[0])
        if template.cycles and "rate_rpm" in burst_values:
            raise InputError("`burst_values['rate_rpm']` fixes the shots' rate, but the operating group times them "
                             "(the rate emerges): leave it out, or vary the group's fields (m_c, k_s, J_c, ...)",
                             field="rate_rpm")
        if rows is None:
            rows = np.tile(template.row_values(), (n, 1))
        for k in burst_values:
            col = float_array(f"burst_values[{k!r}]", burst_values[k], 1)
            if col.shape[0] != n:
                raise InputError(f"`burst_values[{k!r}]` needs length {n}, got {col.shape[0]}")
            rows[:, ROW_FIELDS.index(k)] = col
    return template, rows


def simulate_batch(params: ParamsInput, burst: Union[Burst, Sequence[Burst], None] = None, *,
                   base: Optional[Params] = None, burst_values: Optional[Mapping[str, Any]] = None,
                   t_end: Optional[float] = None, t_eval: Any = None, rtol: float = SOLVER_DEFAULTS["rtol"],
                   atol: float = SOLVER_DEFAULTS["atol"],
                   gravity: str = SOLVER_DEFAULTS["gravity"], max_steps: int = DEFAULT_MAX_STEPS,
                   threads: Optional[int] = None, row_offset: int = 0,
                   model: Optional[str] = None, method: str = SOLVER_DEFAULTS["method"],
                   check_plausible: bool = True) -> BatchResult:
    """Simulate N trajectories in parallel in the Rust core (the GIL is released).

    Parameters
    ----------
    params : Params, sequence of Params, mapping or (N, P) array
        The N parameter sets. A mapping gives equal-length arrays for the varied
        fields, e.g. ``{"K1": k1s, "C2": c2s}``, the rest taken from ``base``. An
        array has ``len(FIELDS)`` columns in the model's ``FIELDS`` order (SI, K2
        and C2 per radian): ``Params.FIELDS`` (15), ``SpatialParams.FIELDS`` (20).
    burst : Burst or sequence of N Bursts, optional
        One burst for every row, or one per row (same shape, rounds and table).
    base : Params, optional
        Fields not given in a mapping ``params`` (Table 1 by default).
    burst_values : mapping, optional
        Per-row arrays for ``impulse`` (N s), ``duration`` (s), ``rate_rpm``
        (1/min), ``barrel_time`` (s), ``muzzle_velocity`` (m/s) and the device's fractions,
        and for a burst whose operating group times the shots (``Burst.group``) the
        group's fields (``m_c`` (kg), ``k_s`` (N/m), ``J_c`` (N s), ...:
        :data:`shoulderfire.inputs.mechanism.GROUP_VARIABLES`), overriding ``burst``'s values.
        With a cycling group, ``cycle`` says what the mechanism did in each row (a
        short-stroke is an outcome of its row, not an error). Every row ends at one time, so
        that a population's ``theta_end`` is measured at one instant: the ``t_end`` given, or
        by default room for every round at 300 rpm plus one nominal period
        (:func:`shoulderfire.solve.cycling.cycle_t_end`; a single :func:`simulate` ends
        earlier, once its burst is decided).
    t_end, t_eval, rtol, atol, gravity, max_steps, method
        As in :func:`simulate`; ``t_eval`` (s) returns ``samples``. ``t_end`` by
        default follows the burst (rounds x 60 / rate_rpm, the slowest row's rate).
    threads : int, optional
        Worker threads, 1 to ``shoulderfire._core.MAX_THREADS`` (4 per CPU, at least
        64); all cores (or ``RAYON_NUM_THREADS``) by default. Results do not depend on it.
    row_offset : int
        Index of the first row in error messages, for callers that solve one chunk
        of a larger design (Monte Carlo samples, say).
    model : {"planar", "spatial"}, optional
        The model; by default that of ``base``, else of ``params`` (SpatialParams:
        spatial), else planar.
    check_plausible : bool
        Warn (ParameterWarning) about rows outside the plausible ranges
        (:mod:`shoulderfire.util.plausible`). The analyses pass False for their internal
        batches and check their design box once instead.

    Returns
    -------
    BatchResult

    Raises
    ------
    shoulderfire.InputError
        A malformed array or a bad row; the message gives the row index and field.
    shoulderfire.InputTooLargeError
        The outputs (rows x rounds, rows x len(t_eval) x 4) cannot be allocated.
    """
    burst = default_burst() if burst is None else burst
    threads = check_threads(threads)
    row_offset = integer("row_offset", row_offset, low=0)
    model = _batch_model(params, base, model).MODEL
    mat = params_matrix(params, base, model)
    burst_values, group_values = _split_group_values(burst, burst_values)
    template, rows = _burst_rows(burst, burst_values, mat.shape[0], row_offset)
    rates = None if rows is None else rows[:, ROW_FIELDS.index("rate_rpm")]
    _check_yaw_inputs(model, template.kappa_h if rows is None else rows[:, ROW_FIELDS.index("kappa_h")])
    if template.cycles:  # every row ends at one time: the default bound, or the t_end given
        t_end = cycle_t_end(template) if t_end is None else check_cycle_t_end(template, t_end)
    options = _solver_options(t_end, rtol, atol, gravity, max_steps, method, template, rates)
    t_arr = _t_eval_array(t_eval)
    out, cycle = _solve_rows(mat, model, template, rows, group_values, options, t_arr, threads, row_offset)
    fields = schema.batch(out, model)
    cycle = _flag_unstable(fields, cycle, _unstable_rows((model, mat), mat.shape[0]), model)
    v_free, e_free = free_recoil(_axial_impulses(template, rows), mat[:, MODELS[model].FIELDS.index("MA")])
    if check_plausible:  # after the core has validated every row: a bad row is an error first
        _check_batch_plausible(model, mat, template, rows, group_values, options.t_end, v_free)
    samples = out.get("samples")
    v0 = np.full(mat.shape[0], template.muzzle_velocity) if rows is None \
        else rows[:, ROW_FIELDS.index("muzzle_velocity")].copy()
    return BatchResult(samples=None if samples is None else np.swapaxes(samples, 1, 2), t_eval=t_arr, model=model,
                       method=method, free_recoil_velocity=v_free, free_recoil_energy=e_free, param_rows=mat,
                       muzzle_velocity=v0, cycle=cycle, **fields)
