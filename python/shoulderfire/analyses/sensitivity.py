"""Sensitivity of the burst to shooter parameters.

- :func:`oat`: one-at-a-time sweeps, the paper's Figure 5 and its spread at 100 m;
- :func:`sobol`: variance-based first/total (and second) order indices;
- :func:`morris`: elementary-effects screening.

Sobol and Morris sample and analyse with SALib (the standard estimators); each
design is solved in one :func:`~shoulderfire.simulate_batch` call.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Callable, Dict, List, Mapping, Optional, Sequence, Tuple

import numpy as np

from ..inputs.burst import Burst
from ..inputs.params import Params, model_params
from ..inputs.population import Gaussian
from ..metrics.outputs import At
from ..metrics.outputs import get as get_output
from ..solve.simulation import Status
from ..util._repr import ShortRepr
from ..util.errors import InputError, SolveError
from ..util.validation import check_memory, flag, integer
from .doe import UNITS, check_names, design_row_bytes, evaluate_objective, population, relative_bounds, spread_at_range


def _check_objective(objective: str, params: Params, at: At) -> str:
    return get_output(objective, model=params.MODEL, at=at).name


@dataclass(frozen=True, repr=False)
class OATResult(ShortRepr):
    """One-at-a-time sensitivity curves.

    Attributes
    ----------
    names : tuple of str
    values : dict name -> ndarray (points,)
        The varied field's values (SI units of the field).
    factors : dict name -> ndarray (points,)
        ``values / base`` (1 = the base value).
    curves : dict name -> ndarray (points,)
        The objective at each value (rad for angles, m for peak_recoil).
    spread : dict name -> float
        Spread over the sweep: R (max tan - min tan) for angle objectives (m at
        ``range_m``), max - min otherwise; NaN when a solve failed.
    ranking : list of str
        Names by decreasing spread, only those whose sweep was solved (see :meth:`failed`).
    base_objective : float
        The objective at the base parameters.
    n_failed : int
        Solves that did not succeed (their curve points are NaN).
    """

    names: Tuple[str, ...]
    values: Dict[str, np.ndarray]
    factors: Dict[str, np.ndarray]
    curves: Dict[str, np.ndarray]
    spread: Dict[str, float]
    ranking: List[str]
    objective: str
    range_m: float
    base_objective: float
    n_failed: int

    def _repr_items(self) -> list:
        unit = "m" if get_output(self.objective).is_angle else get_output(self.objective).unit
        return [("objective", self.objective), ("names", ", ".join(self.names)),
                ("ranking", " > ".join(self.ranking) or "none"),
                ("spread", ", ".join(f"{n} {self.spread[n]:.4g}" for n in self.ranking) + f" {unit}"),
                ("failed solves", str(self.n_failed))] + (
                    [("not ranked", ", ".join(self.failed()))] if self.failed() else [])

    def report(self) -> str:
        """The spreads, ranked, with each parameter's sweep."""
        unit = "m at %g m" % self.range_m if get_output(self.objective).is_angle else get_output(self.objective).unit
        lines = [f"One-at-a-time sensitivity of {self.objective}: each parameter over its sweep, others at base",
                 "", f"  {'rank':>4}  {'param':<12}{'low':>12}{'high':>12}  {'unit':<10}  spread ({unit})"]
        for i, n in enumerate(self.ranking):
            lo, hi = self.values[n][0], self.values[n][-1]
            lines.append(f"  {i + 1:>4}  {n:<12}{lo:>12.5g}{hi:>12.5g}  {UNITS[n]:<10}  {self.spread[n]:.4f}")
        failed = self.failed()
        if failed:
            lines.append(f"  not ranked, the objective is undefined somewhere on the sweep (a failed solve, or a "
                         f"burst without it, such as the cyclic rate of a short-stroked burst): {', '.join(failed)} "
                         f"({self.n_failed} failed solves in all)")
        return "\n".join(lines)

    def failed(self) -> List[str]:
        """The parameters whose sweep has a failed solve or an undefined objective (no
        spread, not ranked)."""
        return [n for n in self.names if n not in self.ranking]

    def rows(self) -> List[Dict[str, Any]]:
        """One row per solve of the sweeps (for CSV)."""
        return [{"parameter": n, "factor": f, "value": v, self.objective: y}
                for n in self.names for f, v, y in zip(self.factors[n], self.values[n], self.curves[n])]

    def to_dict(self) -> Dict[str, Any]:
        """Plain-Python form (lists), e.g. for JSON."""
        return {
            "objective": self.objective, "range_m": self.range_m, "base_objective": self.base_objective,
            "ranking": list(self.ranking), "n_failed": self.n_failed,
            "parameters": {n: {"values": self.values[n].tolist(), "factors": self.factors[n].tolist(),
                               "objective": self.curves[n].tolist(), "spread": self.spread[n],
                               "unit": UNITS[n]} for n in self.names},
        }

    def to_frame(self):
        """Long-form pandas DataFrame: parameter, factor, value, objective."""
        import pandas as pd

        return pd.DataFrame([
            {"parameter": n, "factor": f, "value": v, self.objective: y}
            for n in self.names for f, v, y in zip(self.factors[n], self.values[n], self.curves[n])
        ])

    def plot(self, ax: Any = None, **kw: Any):
        """Figure 5: objective against the factor, one curve per parameter."""
        from ..plots.plotting import plot_oat

        return plot_oat(self, ax=ax, **kw)

    def tornado(self, ax: Any = None, **kw: Any):
        """Bar chart of the spread per parameter, largest on top."""
        from ..plots.plotting import plot_tornado

        return plot_tornado(self, ax=ax, **kw)


def oat(params: Optional[Params] = None, burst: Optional[Burst] = None,
        names: Sequence[str] = ("K1", "K2", "C1", "C2"), span: float = 0.5, points: int = 21,
        range_m: float = 100.0, objective: str = "theta_end",
        bounds: Optional[Mapping[str, Sequence[float]]] = None, threads: Optional[int] = None,
        executor: Any = None, model: Optional[str] = None, target: Any = None, progress: bool = True,
        **solve_kw: Any) -> OATResult:
    """One-at-a-time sensitivity, as in the paper's Figure 5.

    Each named field is swept over [1 - span, 1 + span] x its base value (or over
    ``bounds[name]``), the others held at their base; all ``len(names) * points``
    solves (plus the base point) run in one batch.

    Parameters
    ----------
    params, burst : optional
        The base point (the model's defaults and the default burst).
    names : sequence of str
        Any field of the model's parameters (the yaw fields with the spatial model),
        or the burst fields impulse, duration, rate_rpm, barrel_time.
    span : float
        Relative half-width of the sweep (0.5 = +-50 %).
    points : int
        Points per sweep (>= 2), evenly spaced.
    range_m : float
        Target range for the spread (m).
    objective : str
        A registered output (:data:`shoulderfire.OUTPUTS`): ``theta_end``, ``peak_pitch``,
        ``burst_spread``, the spatial ``psi_end``, the group statistics, the hit
        probabilities (with ``target``), ...
    model : {"planar", "spatial"}, optional
        The model; by default that of ``params``.
    target : shoulderfire.Target, optional
        The target of the hit-probability objectives.
    progress : bool
        A progress bar on stderr when it is a terminal and the design takes long.
    bounds : mapping, optional
        Absolute (low, high) per name, overriding ``span``.
    executor : optional
        A ``concurrent.futures`` executor or ``dask.distributed.Client`` to run the
        design in chunks; the result is identical to a local run.
    **solve_kw
        ``t_end``, ``rtol``, ``atol``, ``gravity``, ``max_steps`` for every solve.
    """
    params = model_params(params, model)
    burst = Burst() if burst is None else burst
    names = check_names(names, params=params)
    at = At.of(range_m, target)
    range_m = at.range_m
    objective = _check_objective(objective, params, at)
    points = integer("points", points, low=2, high=10**7)
    lims = relative_bounds(names, params, burst, span, bounds)
    from .doe import base_value

    sweeps = {n: np.linspace(*lims[n], int(points)) for n in names}
    # One design: every sweep stacked, other fields at base; plus the base point last.
    columns = {n: np.full(len(names) * points + 1, base_value(n, params, burst)) for n in names}
    for i, n in enumerate(names):
        columns[n][i * points:(i + 1) * points] = sweeps[n]
    y, status = evaluate_objective(columns, params, burst, objective, at=at, threads=threads,
                                   executor=executor, progress=progress, desc="OAT", **solve_kw)
    curves = {n: y[i * points:(i + 1) * points] for i, n in enumerate(names)}
    spread = {n: spread_at_range(curves[n], objective, range_m) for n in names}
    # Rank only what was computed: a sweep with a failed solve has no spread.
    ranking = sorted((n for n in names if not math.isnan(spread[n])), key=lambda n: -spread[n])
    factors = {}
    for n in names:
        b = base_value(n, params, burst)
        factors[n] = sweeps[n] / b if b != 0 else np.full(points, np.nan)
    return OATResult(names=names, values=sweeps, factors=factors, curves=curves, spread=spread,
                     ranking=ranking, objective=objective, range_m=float(range_m),
                     base_objective=float(y[-1]), n_failed=int((status != 0).sum()))


# ---------------------------------------------------------------- global methods


@dataclass(frozen=True, repr=False)
class GlobalResult(ShortRepr):
    """Indices of a global method, one row per parameter, with confidence intervals.

    Attributes
    ----------
    method : {"sobol", "morris"}
    names : tuple of str
    bounds : dict name -> (low, high)
    indices : dict column -> ndarray (len(names),)
        Sobol: ``S1``, ``S1_conf``, ``ST``, ``ST_conf``; Morris: ``mu``, ``mu_star``,
        ``mu_star_conf``, ``sigma``.
    S2, S2_conf : ndarray (d, d) or None
        Sobol second-order indices (upper triangle), when asked for.
    n_evaluations : int
        Solves (model evaluations) used.
    n_failed : int
        Failed solves; the analysis refuses to run when any failed.
    population : str or None
        The population the inputs were drawn from, in words (None: uniform ranges).
    """

    method: str
    names: Tuple[str, ...]
    bounds: Dict[str, Tuple[float, float]]
    indices: Dict[str, np.ndarray]
    objective: str
    n_evaluations: int
    n_failed: int = 0
    S2: Optional[np.ndarray] = None
    S2_conf: Optional[np.ndarray] = None
    samples: Optional[np.ndarray] = field(default=None, repr=False)
    outputs: Optional[np.ndarray] = field(default=None, repr=False)
    population: Optional[str] = field(default=None)

    def display(self) -> Tuple[str, float]:
        """The unit the indices are shown in and its scale: Sobol indices are fractions of
        the variance; Morris' effects are in the objective's display unit (the plot's),
        per full range of the parameter (SALib's normalised inputs)."""
        if self.method == "sobol":
            return "fraction of variance", 1.0
        out = get_output(self.objective)
        return f"{out.display_unit or out.unit} per range", out.display_scale

    def _repr_items(self) -> list:
        key = "ST" if self.method == "sobol" else "mu_star"
        unit, scale = self.display()
        return [("method", self.method), ("objective", self.objective), ("ranking", " > ".join(self.ranking())),
                (key, ", ".join(f"{n} {scale * v:.3g}" for n, v in zip(self.names, self.indices[key])) + f" ({unit})"),
                ("model runs", f"{self.n_evaluations:,}")]

    def report(self) -> str:
        """The indices as a table with their unit, with each parameter's range and unit."""
        cols = list(self.indices)
        unit, scale = self.display()
        lines = [f"{self.method.capitalize()} indices of {self.objective} ({self.n_evaluations:,} model runs); "
                 f"indices in {unit}"]
        if self.population:
            lines.append(f"  inputs drawn from {self.population} (low, high: its 0.1 and 99.9 % quantiles)")
        lines += ["",
                 f"  {'param':<10}{'low':>11}{'high':>11}  {'unit':<10}" + "".join(f"{c:>14}" for c in cols)]
        for i, n in enumerate(self.names):
            lo, hi = self.bounds[n]
            lines.append(f"  {n:<10}{lo:>11.4g}{hi:>11.4g}  {UNITS[n]:<10}"
                         + "".join(f"{scale * self.indices[c][i]:>14.4g}" for c in cols))
        lines.append(f"  ranking: {' > '.join(self.ranking())}")
        return "\n".join(lines)

    def rows(self) -> List[Dict[str, Any]]:
        """One row per parameter: its range and indices (for CSV)."""
        return [{"parameter": n, "low": self.bounds[n][0], "high": self.bounds[n][1],
                 **{c: self.indices[c][i] for c in self.indices}} for i, n in enumerate(self.names)]

    def to_dict(self) -> Dict[str, Any]:
        d = {"method": self.method, "objective": self.objective, "n_evaluations": self.n_evaluations,
             "parameters": {n: {k: float(v[i]) for k, v in self.indices.items()} | {"bounds": list(self.bounds[n])}
                            for i, n in enumerate(self.names)}}
        if self.S2 is not None and self.S2_conf is not None:
            d["S2"] = self.S2.tolist()
            d["S2_conf"] = self.S2_conf.tolist()
        return d

    def to_frame(self):
        """pandas DataFrame indexed by parameter, one column per index."""
        import pandas as pd

        return pd.DataFrame(self.indices, index=pd.Index(self.names, name="parameter"))

    def ranking(self) -> List[str]:
        """Names by decreasing total-order index (Sobol) or mu* (Morris)."""
        key = self.indices["ST" if self.method == "sobol" else "mu_star"]
        return [self.names[i] for i in np.argsort(-key, kind="stable")]

    def plot(self, ax: Any = None, **kw: Any):
        """Bar chart of the indices with their confidence intervals."""
        from ..plots.plotting import plot_indices

        return plot_indices(self, ax=ax, **kw)


def _problem(names: Sequence[str], lims: Mapping[str, Tuple[float, float]]) -> Dict[str, Any]:
    return {"num_vars": len(names), "names": list(names), "bounds": [list(lims[n]) for n in names]}


def _model_evaluator(params: Params, burst: Burst, names: Sequence[str], objective: str, at: At,
                     threads: Optional[int], executor: Any, solve_kw: Mapping[str, Any], progress: bool,
                     desc: str) -> Callable[[np.ndarray], np.ndarray]:
    def run(x: np.ndarray) -> np.ndarray:
        y, status = evaluate_objective({n: x[:, i] for i, n in enumerate(names)}, params, burst, objective,
                                       at=at, threads=threads, executor=executor, progress=progress, desc=desc,
                                       **solve_kw)
        bad = np.flatnonzero(status != 0)
        if bad.size:
            raise SolveError(
                f"{bad.size} of {len(y)} solves failed (first: row {bad[0]}, {Status(int(status[bad[0]])).message}); "
                "narrow the bounds or loosen max_steps before computing indices")
        undefined = np.flatnonzero(~np.isfinite(y))
        if undefined.size:  # solved, but without the objective: indices of NaN would be silently wrong
            raise SolveError(
                f"the objective {objective!r} is undefined for {undefined.size} of {len(y)} solved rows (first: row "
                f"{undefined[0]}), a burst without it such as the cyclic rate of one that short-stroked; narrow "
                "the bounds or choose another objective before computing indices")
        return y
    return run


#: Morris' grid in probability space: the central 99.8 % of an unbounded marginal.
MORRIS_QUANTILES = (1e-3, 1 - 1e-3)


def _global_setup(params, burst, names, objective, at, span, bounds, threads, executor, solve_kw, model, progress,
                  desc, dists=None):
    """What Sobol and Morris share: checked names, the ranges, the SALib problem and the
    batch evaluator of the objective. Over uniform ranges by default; over a
    population's own independent marginals with ``dists``: SALib samples the
    probability cube and each marginal's inverse CDF maps it (Sobol' indices do not
    change under such a map; Morris' grid spans the central 99.8 %)."""
    params = model_params(params, model)
    burst = Burst() if burst is None else burst
    objective = _check_objective(objective, params, at)
    if dists is None:
        names = check_names(names, params=params)
        lims = relative_bounds(names, params, burst, span, bounds)
        evaluator = _model_evaluator(params, burst, names, objective, at, threads, executor, solve_kw, progress, desc)
        return names, lims, _problem(names, lims), evaluator, None
    if bounds is not None:
        raise InputError("give `dists` (a population) or `bounds` (uniform ranges), not both")
    pop = population(dists, params, burst)
    if not pop.independent:
        raise InputError(f"{desc}: the population is not independent ({pop.describe()[:120]}...): variance-based "
                         "indices and elementary effects assume independent inputs. Use its marginals "
                         "(population.marginals() for a Gaussian; their correlations are then ignored), or the Monte "
                         "Carlo for the correlated population")
    if isinstance(pop, Gaussian):
        pop = pop.marginals().resolve({n: math.nan for n in pop.names})  # each field its own uniform
    names = pop.names
    lo_q, hi_q = (0.0, 1.0) if desc == "Sobol" else MORRIS_QUANTILES
    cube = {n: (lo_q, hi_q) for n in names}
    inner = _model_evaluator(params, burst, names, objective, at, threads, executor, solve_kw, progress, desc)
    lims = {n: (float(a), float(b)) for n, (a, b) in zip(names, np.array(
        [pop.draw(np.full((1, pop.width), q))[0] for q in MORRIS_QUANTILES]).T)}
    return names, lims, _problem(names, cube), lambda u: inner(pop.draw(np.clip(u, 1e-12, 1 - 1e-12))), pop


def sobol_indices(problem: Mapping[str, Any], evaluate_fn: Callable[[np.ndarray], np.ndarray], n: int, *,
                  second_order: bool = False, seed: Optional[int] = None, num_resamples: int = 100,
                  conf_level: float = 0.95) -> Dict[str, Any]:
    """Saltelli sampling and Sobol analysis (SALib) of any vectorised function.

    ``n`` is the base sample size (a power of 2); the design has n (d + 2) rows,
    or n (2 d + 2) with second-order indices.
    """
    from SALib.analyze import sobol as sobol_analyze
    from SALib.sample import sobol as sobol_sample

    n = integer("n", n, low=2, high=2**30)
    second_order = flag("second_order", second_order)
    if n & (n - 1):
        raise InputError(f"`n` must be a power of 2 >= 2 (Sobol' sequence balance), got {n!r}")
    d = int(problem["num_vars"])
    check_memory(f"Sobol' with n = {n}", n * ((2 * d + 2) if second_order else (d + 2)), design_row_bytes(d + 1),
                 "lower `n`")
    x = sobol_sample.sample(dict(problem), int(n), calc_second_order=second_order, seed=seed)
    y = np.asarray(evaluate_fn(x), dtype=np.float64)
    res = sobol_analyze.analyze(dict(problem), y, calc_second_order=second_order,
                                num_resamples=num_resamples, conf_level=conf_level, seed=seed)
    return {"x": x, "y": y, "res": res}


def sobol(params: Optional[Params] = None, burst: Optional[Burst] = None,
          names: Sequence[str] = ("K1", "K2", "C1", "C2"), *, n: int = 1024, span: float = 0.5,
          bounds: Optional[Mapping[str, Sequence[float]]] = None, objective: str = "theta_end",
          range_m: float = 100.0, second_order: bool = False, seed: Optional[int] = None, num_resamples: int = 100,
          conf_level: float = 0.95, keep: bool = False, threads: Optional[int] = None,
          executor: Any = None, model: Optional[str] = None, target: Any = None, progress: bool = True,
          dists: Any = None, **solve_kw: Any) -> GlobalResult:
    """Sobol' indices of the objective over uniform parameter ranges (SALib).

    Parameters
    ----------
    names : sequence of str
        Fields to vary (Params fields or burst impulse/duration/rate_rpm/barrel_time).
    n : int
        Base sample size, a power of 2; the model runs n (d + 2) times
        (n (2d + 2) with ``second_order``).
    span, bounds :
        Uniform ranges: base x (1 -+ span) unless ``bounds[name] = (low, high)``
        (units of the field).
    dists : mapping or Population, optional
        Instead of uniform ranges, the population's own distributions (its fields
        replace ``names``): independent marginals (a mapping of field -> distribution,
        an :class:`~shoulderfire.inputs.population.Independent`, or a Gaussian without
        correlations). A correlated, empirical or mixed population is refused: Sobol'
        indices assume independent inputs (use its marginals, or the Monte Carlo).
    objective : str
        Batch output to analyse (see :data:`shoulderfire.OUTPUTS`).
    range_m : float
        Target range (m) for the outputs measured at the target (``burst_spread``,
        ``impact``, group statistics, hit probabilities); the angles do not depend on it.
    model : {"planar", "spatial"}, optional
        The model; by default that of ``params``.
    target : shoulderfire.Target, optional
        The target of the hit-probability objectives.
    progress : bool
        A progress bar on stderr when it is a terminal and the design takes long.
    seed : int, optional
        Seeds the scrambled Sobol' sequence and the bootstrap.
    keep : bool
        Keep the design and outputs on the result.
    executor : optional
        Evaluate the design in chunks on a ``concurrent.futures`` executor or a
        ``dask.distributed.Client`` (identical numbers).
    """
    keep = flag("keep", keep)
    names, lims, problem, evaluator, pop = _global_setup(params, burst, names, objective, At.of(range_m, target),
                                                         span, bounds, threads, executor, solve_kw, model, progress,
                                                         "Sobol", dists)
    out = sobol_indices(problem, evaluator, n,
                        second_order=second_order, seed=seed, num_resamples=num_resamples,
                        conf_level=conf_level)
    res = out["res"]
    indices = {k: np.asarray(res[k], dtype=float) for k in ("S1", "S1_conf", "ST", "ST_conf")}
    return GlobalResult(method="sobol", names=tuple(names), bounds=lims, indices=indices, objective=objective,
                        n_evaluations=len(out["y"]), S2=np.asarray(res["S2"]) if second_order else None,
                        S2_conf=np.asarray(res["S2_conf"]) if second_order else None,
                        samples=_kept_samples(out["x"], pop) if keep else None, outputs=out["y"] if keep else None,
                        population=None if pop is None else pop.describe())


def morris_indices(problem: Mapping[str, Any], evaluate_fn: Callable[[np.ndarray], np.ndarray], trajectories: int,
                   *, levels: int = 4, seed: Optional[int] = None, num_resamples: int = 100,
                   conf_level: float = 0.95) -> Dict[str, Any]:
    """Morris sampling and elementary-effects analysis (SALib) of any vectorised function."""
    from SALib.analyze import morris as morris_analyze
    from SALib.sample import morris as morris_sample

    trajectories = integer("trajectories", trajectories, low=2, high=10**7)
    levels = integer("levels", levels, low=2, high=10**6)
    if levels % 2:
        raise InputError(f"`levels` must be an even integer >= 2, got {levels!r}")
    d = int(problem["num_vars"])
    check_memory(f"Morris with {trajectories} trajectories", trajectories * (d + 1), design_row_bytes(d + 1),
                 "lower `trajectories`")
    x = morris_sample.sample(dict(problem), int(trajectories), num_levels=int(levels), seed=seed)
    y = np.asarray(evaluate_fn(x), dtype=np.float64)
    res = morris_analyze.analyze(dict(problem), x, y, num_resamples=num_resamples, conf_level=conf_level,
                                 num_levels=int(levels), seed=seed)
    return {"x": x, "y": y, "res": res}


def morris(params: Optional[Params] = None, burst: Optional[Burst] = None,
           names: Sequence[str] = ("K1", "K2", "C1", "C2"), *, trajectories: int = 100, levels: int = 4,
           span: float = 0.5, bounds: Optional[Mapping[str, Sequence[float]]] = None,
           objective: str = "theta_end", range_m: float = 100.0, seed: Optional[int] = None,
           num_resamples: int = 100, conf_level: float = 0.95, keep: bool = False, threads: Optional[int] = None,
           executor: Any = None, model: Optional[str] = None, target: Any = None, progress: bool = True,
           dists: Any = None, **solve_kw: Any) -> GlobalResult:
    """Morris elementary-effects screening (SALib): mu, mu*, sigma per parameter.

    The model runs ``trajectories * (d + 1)`` times. ``mu_star`` is in the
    objective's units (rad for angles) per unit of the normalised range; ``range_m``
    (m), ``model``, ``target``, ``progress`` and ``dists`` as in :func:`sobol` (with a
    population, the grid lies in probability space over each marginal's central 99.8 %,
    and the effects are per that range of probability).
    """
    keep = flag("keep", keep)
    names, lims, problem, evaluator, pop = _global_setup(params, burst, names, objective, At.of(range_m, target),
                                                         span, bounds, threads, executor, solve_kw, model, progress,
                                                         "Morris", dists)
    out = morris_indices(problem, evaluator, trajectories, levels=levels, seed=seed, num_resamples=num_resamples,
                         conf_level=conf_level)
    res = out["res"]
    indices = {k: np.asarray(res[k], dtype=float) for k in ("mu", "mu_star", "mu_star_conf", "sigma")}
    return GlobalResult(method="morris", names=tuple(names), bounds=lims, indices=indices, objective=objective,
                        n_evaluations=len(out["y"]), samples=_kept_samples(out["x"], pop) if keep else None,
                        outputs=out["y"] if keep else None, population=None if pop is None else pop.describe())


def _kept_samples(x: np.ndarray, pop: Any) -> np.ndarray:
    """The design in the fields' units (a population's is drawn in probability space)."""
    return x if pop is None else pop.draw(x)
