"""Design optimisation: minimise muzzle climb (or spread, or recoil) over chosen
shooter or weapon parameters within bounds, optionally robustly over a population
of shooters. scipy's differential_evolution drives the search; each generation is
one vectorised objective call, i.e. one `simulate_batch` for the whole population.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Callable, Dict, Iterable, List, Mapping, Optional, Sequence, Tuple, Union

import numpy as np

from ..inputs.burst import Burst
from ..inputs.distributions import from_spec
from ..inputs.params import Params, model_params
from ..metrics.outputs import At
from ..metrics.outputs import get as get_output
from ..solve.simulation import BatchResult
from ..util import plausible
from ..util._repr import ShortRepr
from ..util.errors import InputError, InputTypeError, SolveError
from ..util.progress import bar as progress_bar
from ..util.validation import bounds as check_bounds
from ..util.validation import check_memory, flag, integer
from .doe import UNITS, base_value, check_names, design_row_bytes, evaluate
from .montecarlo import normalize_seed

#: The robust population's size per candidate by default: the one home of it (the command
#: line's --robust-n reads it), so that the API and the CLI give the same answer.
ROBUST_N = 256


@dataclass(frozen=True)
class Robust:
    """Evaluate each candidate over a population of shooters (the same draws for every
    candidate) and optimise a statistic of the objective over it.

    Parameters
    ----------
    dists : mapping name -> distribution
        The population: each field's distribution, as in Monte Carlo
        (``"normal:rel_sd=0.1"``, a mapping, or a Distribution).
    n : int
        Shooters per candidate (>= 2; default :data:`~shoulderfire.analyses.optimization.ROBUST_N`).
    stat : str
        ``"mean"`` or a percentile ``"pNN"`` (``"p95"``: the 95th percentile over the
        population).
    seed : optional
        Seeds the population's draws (default 0).
    """

    dists: Mapping[str, Any] = field(default_factory=dict)
    n: int = ROBUST_N
    stat: str = "mean"
    seed: Any = 0

    def __post_init__(self) -> None:
        if not isinstance(self.dists, Mapping):
            raise InputTypeError(f"`robust.dists` must map field names to distributions, got "
                                 f"{type(self.dists).__name__}")
        object.__setattr__(self, "n", integer("robust['n']", self.n, low=2, high=10**7))
        self.statistic()  # refuses a bad `stat` now, not at the first generation

    @classmethod
    def of(cls, value: Any) -> Optional["Robust"]:
        """A Robust from itself, a mapping of its fields (``{"dists": ..., "n": ...}``) or None."""
        if value is None or isinstance(value, Robust):
            return value
        if not isinstance(value, Mapping):
            raise InputTypeError(f"`robust` must be a Robust or a mapping, got {type(value).__name__}")
        unknown = sorted(set(value) - {"dists", "n", "stat", "seed"})
        if unknown:
            raise InputError(f"`robust`: unknown key(s) {unknown}; allowed dists, n, stat, seed")
        return cls(**{"dists": value.get("dists") or {}, **{k: v for k, v in value.items() if k != "dists"}})

    def statistic(self) -> Callable[[np.ndarray], np.ndarray]:
        """The statistic over the population's axis (1) of an (candidates, n) array."""
        which = self.stat
        if which == "mean":
            return lambda v: v.mean(axis=1)
        if isinstance(which, str) and which.startswith("p") and which[1:].replace(".", "", 1).isdigit():
            q = float(which[1:])
            if not 0 <= q <= 100:
                raise InputError(f"`robust['stat']` percentile must be in [0, 100], got {q}")
            return lambda v: np.percentile(v, q, axis=1)
        raise InputError(f"`robust['stat']` must be 'mean' or 'pNN' (a percentile), got {which!r}")

    def population(self, params: Params, burst: Burst, design: Sequence[str]) -> Dict[str, np.ndarray]:
        """The drawn population: field -> its n values (SI), none of them a design variable."""
        pop_names = check_names(tuple(self.dists), "robust['dists']", params=params)
        clash = sorted(set(pop_names) & set(design))
        if clash:
            raise InputError(f"{clash} are both design variables and population variables")
        rng = np.random.Generator(np.random.PCG64(normalize_seed(self.seed)))
        u = rng.random((self.n, len(pop_names)))
        return {nm: from_spec(self.dists[nm], nm).resolve(base_value(nm, params, burst)).ppf(u[:, j])
                for j, nm in enumerate(pop_names)}

def objective_function(name: str, model: Optional[str] = None,
                       at: Optional[At] = None) -> Tuple[Callable[[BatchResult, At], np.ndarray], str]:
    """What optimising the registry output ``name`` means: (function of a batch and the
    :class:`~shoulderfire.metrics.outputs.At`, unit). A signed output (theta_end) is minimised in
    magnitude; an output with ``maximize`` (hit probabilities) is maximised, see
    :func:`optimize`."""
    out = get_output(name, model=model, at=at)
    if out.signed:
        return (lambda b, at: np.abs(out(b, at))), out.unit
    return out, out.unit


@dataclass(frozen=True, repr=False)
class OptimizationResult(ShortRepr):
    """Best design found.

    Attributes
    ----------
    values : dict name -> float
        The optimal values (units of each field).
    fun : float
        The objective there (rad or m; for ``robust`` the population statistic).
    history : ndarray
        Best objective after each generation.
    params, burst : the optimal model.
    """

    names: Tuple[str, ...]
    values: Dict[str, float]
    fun: float
    objective: str
    unit: str
    success: bool
    message: str
    nit: int
    n_evaluations: int
    history: np.ndarray = field(repr=False)
    params: Params = field(repr=False)
    burst: Burst = field(repr=False)
    #: The population statistic optimised with ``robust`` ("mean", "p95"), else None.
    robust_stat: Optional[str] = None
    #: True when the objective was maximised (hit probabilities).
    maximized: bool = False
    #: The design box: name -> (low, high).
    bounds: Dict[str, Tuple[float, float]] = field(default_factory=dict)
    #: The objective at the given design (the base values of the varied fields), for
    #: comparison; NaN where that design is outside the box or fails to solve.
    baseline: float = math.nan

    def rows(self) -> List[Dict[str, Any]]:
        """One row per design variable: its optimal value and unit (for CSV)."""
        return [{"parameter": n, "value": v, "unit": UNITS[n]} for n, v in self.values.items()]

    def on_bounds(self, rel: float = 1e-3) -> Dict[str, str]:
        """The variables whose optimum sits within ``rel`` of its range from a bound:
        name -> "lower" or "upper" (the optimum may lie beyond: widen that bound)."""
        out = {}
        for n, v in self.values.items():
            lo, hi = self.bounds[n]
            if v - lo <= rel * (hi - lo):
                out[n] = "lower"
            elif hi - v <= rel * (hi - lo):
                out[n] = "upper"
        return out

    def _repr_items(self) -> list:
        return [("objective", self.objective), ("fun", f"{self.fun:.6g} {self.unit}"),
                ("values", ", ".join(f"{n} = {v:.6g} {UNITS[n]}" for n, v in self.values.items())),
                ("on bounds", ", ".join(f"{n} ({b})" for n, b in self.on_bounds().items()) or "none"),
                ("generations", str(self.nit)), ("solves", f"{self.n_evaluations:,}")]

    def report(self) -> str:
        """The optimum, its objective value with unit, the variables that sit on a bound,
        and the optimiser's message."""
        how = f" (robust: {self.robust_stat} over the population)" if self.robust_stat else ""
        from ..metrics.outputs import OUTPUTS

        value = OUTPUTS[self.objective].display(self.fun) if self.objective in OUTPUTS else f"{self.fun:.6g}"
        lines = [f"{'Maximised' if self.maximized else 'Minimised'} {self.objective}{how}: "
                 f"{value} after {self.nit} generations, {self.n_evaluations:,} solves", ""]
        edge = self.on_bounds()
        for r in self.rows():
            n = r["parameter"]
            note = (f"  at its {edge[n]} bound {self.bounds[n][0 if edge[n] == 'lower' else 1]:g}: the optimum may "
                    "lie beyond it" if n in edge else "")
            lines.append(f"  {n:<10}{r['value']:>14.6g}  {r['unit']:<10}{note}")
        if math.isfinite(self.baseline):
            lines.append(f"  the given design (base values): {self.baseline:.6g} {self.unit}".rstrip())
        lines.append(f"  differential evolution: {self.message}")
        return "\n".join(lines)

    def to_dict(self) -> Dict[str, Any]:
        return {"values": self.values, "fun": self.fun, "objective": self.objective, "unit": self.unit,
                "on_bounds": self.on_bounds(), "bounds": {n: list(b) for n, b in self.bounds.items()},
                "success": self.success, "message": self.message, "nit": self.nit,
                "n_evaluations": self.n_evaluations, "units": {n: UNITS[n] for n in self.names},
                "baseline": self.baseline if math.isfinite(self.baseline) else None}

    def plot(self, ax: Any = None):
        """Convergence: the best objective per generation."""
        from ..plots.plotting import plot_convergence

        return plot_convergence(self, ax=ax)


class _Abort(Exception):
    """Carries an InputError through scipy, which turns ValueErrors into its own."""

    def __init__(self, error: InputError):
        super().__init__(str(error))
        self.error = error


def _custom_objective(objective: Callable[[BatchResult], Any]) -> Callable[[BatchResult, At], np.ndarray]:
    """A user's objective, checked on every call to return one real number per row."""
    def fn(batch: BatchResult, at: At) -> np.ndarray:
        try:
            out = np.asarray(objective(batch), dtype=np.float64)
        except (TypeError, ValueError) as exc:
            raise _Abort(InputError(f"the objective callable must return one real number per row, and "
                                    f"returned something else: {exc}")) from None
        if out.shape != (len(batch),):
            raise _Abort(InputError(f"the objective callable must return an array of shape ({len(batch)},), "
                                    f"one value per row of the batch, got shape {out.shape}"))
        return out
    return fn


def _objective(objective: Any, params: Params, at: At) -> Tuple[Callable[..., Any], str, str, bool]:
    """(function of a batch and the At, unit, label, maximised?) of ``objective``: a
    registry output's name or a function of a batch."""
    if callable(objective):
        return _custom_objective(objective), "", getattr(objective, "__name__", "custom"), False
    fn, unit = objective_function(objective, params.MODEL, at)
    return fn, unit, objective, get_output(objective).maximize


def _search(candidates: "_Candidates", lims: List[Tuple[float, float]], seed: Any, maxiter: int, popsize: int,
            tol: float, polish: bool, progress: bool) -> Tuple[Any, np.ndarray, float, List[float]]:
    """Differential evolution over ``lims`` (one batch a generation), then the polish:
    (scipy's result, the best point, its value, the best value of each generation)."""
    from scipy.optimize import differential_evolution

    history: List[float] = []
    bar = progress_bar(progress, maxiter, "optimize", unit="generation")
    sign = candidates.sign

    def callback(intermediate_result):  # scipy's new-style callback: the name matters
        history.append(sign * float(intermediate_result.fun))
        bar.update(1)

    # Both the search and the polish call the objective through scipy: the _Abort that
    # carries an InputError through it is unwrapped for both, never shown to the user.
    try:
        try:
            res = differential_evolution(
                candidates, lims, seed=None if seed is None else normalize_seed(seed).generate_state(1)[0],
                maxiter=maxiter, popsize=popsize, tol=tol, polish=False, vectorized=True, updating="deferred",
                callback=callback)
        finally:
            bar.close()
        x_best, f_best = res.x, float(res.fun)
        if not np.isfinite(f_best):
            raise SolveError(f"no candidate design could be solved: {candidates.first_failure or 'no solution'}"
                             " (raise `max_steps`, or check the bounds)")
        if polish:
            x_best, f_best = _polish(candidates, x_best, f_best, lims)
    except _Abort as abort:
        raise abort.error from None
    return res, x_best, f_best, history


class _Candidates:
    """The objective of differential evolution: a (variables, S) array of candidates in,
    one value each out (its sign turned for a maximised output), every candidate solved
    over the robust population in one batch; counts the solves and keeps the first failed
    solve's message for the error when none succeeds."""

    def __init__(self, names: Sequence[str], params: Params, burst: Burst,
                 population: Optional[Dict[str, np.ndarray]], n_per: int, fn: Callable[..., Any], at: At,
                 sign: float, stat: Callable[[np.ndarray], np.ndarray], threads: Optional[int],
                 solve_kw: Mapping[str, Any]):
        self.names, self.params, self.burst, self.population, self.n_per = names, params, burst, population, n_per
        self.fn, self.at, self.sign, self.stat, self.threads, self.solve_kw = fn, at, sign, stat, threads, solve_kw
        self.count = 0
        self.first_failure: Optional[str] = None

    def __call__(self, x: np.ndarray) -> np.ndarray:
        n_cand, n_per = x.shape[1], self.n_per
        cols = {n: np.repeat(x[i], n_per) for i, n in enumerate(self.names)}
        if self.population is not None:
            for nm, v in self.population.items():
                cols[nm] = np.tile(v, n_cand)
        try:
            batch = evaluate(cols, self.params, self.burst, threads=self.threads, **self.solve_kw)
        except InputError as exc:  # scipy would hide it behind its "map-like callable" error
            raise _Abort(exc) from exc
        self.count += len(batch)
        vals = np.asarray(self.fn(batch, self.at), dtype=float).reshape(n_cand, n_per)
        failed = ~batch.success.reshape(n_cand, n_per)
        if failed.any() and self.first_failure is None:
            self.first_failure = batch.messages[int(np.flatnonzero(failed.ravel())[0])]
        vals[failed] = self.sign * np.inf  # a failed solve is never optimal
        return self.sign * self.stat(vals)


def _polish(evaluate_candidates: Callable[[np.ndarray], np.ndarray], x_best: np.ndarray, f_best: float,
            lims: Sequence[Tuple[float, float]]) -> Tuple[np.ndarray, float]:
    """A bounded local polish (L-BFGS-B on the same vectorised objective), kept only
    where it improves; a step that leaves the box or reaches a failed solve is ignored."""
    from scipy.optimize import minimize

    lo, hi = np.array([b[0] for b in lims]), np.array([b[1] for b in lims])

    def one(z: np.ndarray) -> float:
        z = np.asarray(z, dtype=np.float64)
        if not np.isfinite(z).all():  # L-BFGS-B's difference step across an infinite value
            return math.inf
        return float(evaluate_candidates(np.clip(z, lo, hi)[:, None])[0])

    with np.errstate(invalid="ignore", over="ignore"):
        loc = minimize(one, x_best, method="L-BFGS-B", bounds=lims)
    if np.isfinite(loc.fun) and loc.fun < f_best and np.isfinite(loc.x).all():
        return np.clip(loc.x, lo, hi), float(loc.fun)
    return x_best, f_best


def _check_corners(names: Sequence[str], lims: Sequence[Tuple[float, float]], params: Params,
                   burst: Burst) -> None:
    """Every corner of the design box must be a valid model (all of them for up to 10
    variables, else each bound with the others at base), so that a bad bound is
    reported as such before the search starts."""
    import itertools

    corners: Iterable[Tuple[float, ...]]
    if len(names) <= 10:
        corners = itertools.product(*lims)
    else:
        base = [base_value(n, params, burst) for n in names]
        corners = (tuple(v if j == i else base[j] for j in range(len(names))) for i in range(len(names))
                   for v in lims[i])
    for corner in corners:
        values = dict(zip(names, corner))
        where = ", ".join(f"{n} = {v:g}" for n, v in values.items())
        try:
            params.replace(**{n: v for n, v in values.items() if n in type(params).FIELDS})
            burst.replace(**{n: v for n, v in values.items() if n not in type(params).FIELDS})
        except InputError as exc:
            raise InputError(f"`vary`: the bounds reach an invalid model at {where}: {exc}") from None


def optimize(objective: Union[str, Callable[[BatchResult], np.ndarray]] = "theta_end",
             vary: Optional[Mapping[str, Sequence[float]]] = None, params: Optional[Params] = None,
             burst: Optional[Burst] = None, robust: Union[Robust, Mapping[str, Any], None] = None, *,
             range_m: float = 100.0, seed: Any = None, maxiter: int = 100, popsize: int = 15,
             tol: float = 1e-6, polish: bool = True, threads: Optional[int] = None,
             model: Optional[str] = None, target: Any = None, progress: bool = True,
             **solve_kw: Any) -> OptimizationResult:
    """Optimise an objective over parameters within bounds (differential evolution):
    minimise it, or maximise it for the hit probabilities.

    Parameters
    ----------
    objective : str or callable
        ``"theta_end"`` (abs(pitch at t_end), rad; ``"climb_last"`` is the last shot's climb), ``"spread"`` (the burst's
        vertical spread at ``range_m``, m), ``"peak_recoil"`` (m), ``"peak_pitch"``
        (rad), ``"impact"`` (mean abs(impact offset) at ``range_m``, m), any other
        registered output (:data:`shoulderfire.OUTPUTS`; ``"hit_expected"``,
        ``"hit_any"``, ``"hit_mean"`` are maximised and need ``target``), or a function
        of a :class:`~shoulderfire.BatchResult` returning one value per row (minimised).
    vary : mapping name -> (low, high)
        The design variables: any field of the model's parameters (e.g. weapon geometry
        X0, delta, delta_p, the shooter's K1..C2, the spatial model's e, K3, C3) or a
        burst field, in its units.
    robust : Robust or mapping, optional
        A :class:`~shoulderfire.analyses.optimization.Robust` (or its fields as a mapping, ``{"dists": {...}, "n": 256,
        "stat": "mean" | "p95" | ..., "seed": 0}``): each candidate is evaluated over a
        population of shooters drawn from ``dists`` (as in Monte Carlo; the same draws for
        every candidate) and the statistic minimised.
    seed : optional
        Seeds differential evolution.
    maxiter, popsize, tol, polish :
        Passed to ``scipy.optimize.differential_evolution``.
    model : {"planar", "spatial"}, optional
        The model; by default that of ``params``.
    target : shoulderfire.Target, optional
        The target of the hit-probability objectives.
    progress : bool
        A progress bar of the generations on stderr when it is a terminal.
    """
    params = model_params(params, model)
    burst = Burst() if burst is None else burst
    if not isinstance(vary, Mapping) or not vary:
        raise InputError("`vary` must map at least one field to (low, high) bounds")
    names = check_names(tuple(vary), "vary", params=params)
    lims = [check_bounds(f"vary[{n!r}]", vary[n]) for n in names]
    _check_corners(names, lims, params, burst)
    plausible.check_box(dict(zip(names, lims)), "`vary`")
    at = At.of(range_m, target)
    maxiter = integer("maxiter", maxiter, low=1, high=10**6)
    polish = flag("polish", polish)
    popsize = integer("popsize", popsize, low=1, high=10**5)
    fn, unit, label, maximize = _objective(objective, params, at)
    # differential_evolution minimises: a maximised objective enters with its sign turned.
    sign = -1.0 if maximize else 1.0

    robust = Robust.of(robust)
    population = None if robust is None else robust.population(params, burst, names)
    stat: Callable[[np.ndarray], np.ndarray] = (lambda v: v[:, 0]) if robust is None else robust.statistic()
    n_per = 1 if population is None else len(next(iter(population.values())))
    # One generation is one batch: popsize x variables candidates x the population each.
    check_memory("one generation of differential evolution", popsize * len(names) * n_per,
                 design_row_bytes(0, burst.rounds), "lower `popsize` or the robust population `n`")
    candidates = _Candidates(names, params, burst, population, n_per, fn, at, sign, stat, threads, solve_kw)
    res, x_best, f_best, history = _search(candidates, lims, seed, maxiter, popsize, tol, polish, progress)
    values = dict(zip(names, (float(v) for v in x_best)))
    base_x = np.array([base_value(n, params, burst) for n in names])
    inside = all(lo <= v <= hi for v, (lo, hi) in zip(base_x, lims))
    baseline = sign * float(candidates(base_x[:, None])[0]) if inside else math.nan
    p_kw = {n: v for n, v in values.items() if n in type(params).FIELDS}
    b_kw = {n: v for n, v in values.items() if n not in type(params).FIELDS}
    return OptimizationResult(names=names, values=values, fun=sign * f_best, objective=label, unit=unit,
                              success=bool(res.success), message=str(res.message), nit=int(res.nit),
                              n_evaluations=candidates.count, history=np.array(history),
                              params=params.replace(**p_kw), burst=burst.replace(**b_kw),
                              robust_stat=None if robust is None else str(robust.stat),
                              maximized=maximize, bounds=dict(zip(names, lims)),
                              baseline=baseline if math.isfinite(baseline) else math.nan)
