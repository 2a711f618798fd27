"""Predictions with bands: a fitted shooter's output with the band its fit's covariance
gives, and a population's with the band its finite number of shooters gives.

A band is the central ``level`` of the output over draws of what is uncertain: the
fitted values (drawn from their joint normal, the correlations included: drawing each
value alone overstates the band when the estimates trade off), or the population's
mean and covariance (its bootstrap replicates).
"""
from __future__ import annotations

import warnings
from dataclasses import dataclass
from typing import Any, Dict, Optional

import numpy as np

from ..metrics.outputs import At
from ..metrics.outputs import get as get_output
from ..util._repr import ShortRepr
from ..util.errors import InputError, ParameterWarning
from ..util.validation import integer, real
from .doe import evaluate


@dataclass(frozen=True, repr=False)
class Band(ShortRepr):
    """An output's value and its band.

    Attributes
    ----------
    output, unit : str
    value : float
        At the estimate (the fitted shooter; the population's mean output).
    low, high : float
        The central ``level`` of ``draws``.
    level : float
    draws : ndarray
        The output over the draws of what is uncertain (the output's unit).
    """

    output: str
    unit: str
    value: float
    low: float
    high: float
    level: float
    draws: np.ndarray
    #: Shooters left out of a population statistic because their solve failed (over all
    #: replicates; a delayed aim loop unstable for a soft shooter, say).
    n_failed: int = 0
    #: A population band's smallest effective sample size over the value and replicates
    #: (shooters; :func:`population_band`), and the solves it took (0: not a population's).
    ess: float = 0.0
    solves: int = 0

    def _repr_items(self) -> list:
        return [("value", f"{self.value:.6g} {self.unit}"),
                (f"{100 * self.level:g} % band", f"{self.low:.6g} to {self.high:.6g} {self.unit}")]

    def to_dict(self) -> Dict[str, Any]:
        return {"output": self.output, "unit": self.unit, "value": self.value, "low": self.low, "high": self.high,
                "level": self.level, "n": int(self.draws.size), "n_failed": self.n_failed, "ess": self.ess,
                "solves": self.solves}


def band_of(output: str, value: float, draws: np.ndarray, level: float) -> Band:
    """The Band of ``draws`` at ``level`` (finite draws only; all must be)."""
    draws = np.asarray(draws, dtype=np.float64)
    if not np.isfinite(draws).all():
        raise InputError(f"{int((~np.isfinite(draws)).sum())} of the {draws.size} draws give a non-finite "
                         f"{output}: its band is not defined (a solve failed, or the output is undefined there)")
    lo, hi = np.quantile(draws, [(1 - level) / 2, (1 + level) / 2])
    return Band(output=output, unit=get_output(output).unit, value=float(value), low=float(lo), high=float(hi),
                level=level, draws=draws)


def check_level(level: Any) -> float:
    level = real("level", level)
    if not 0 < level < 1:
        raise InputError(f"`level` is the band's probability, in (0, 1), got {level:g}")
    return level


def fit_band(fit: Any, output: str, *, n: int, level: float, seed: Any, range_m: float, target: Any,
             threads: Optional[int]) -> Band:
    """The band of a fitted shooter's ``output`` from the fit's covariance (see
    :meth:`~shoulderfire.analyses.calibration.CalibrationResult.predict`)."""
    get_output(output)
    n = integer("n", n, low=2)
    level = check_level(level)
    shared = [nm for nm in fit.names if nm not in fit.offsets]
    if not shared:
        raise InputError("the fit holds only trigger offsets: the shooter is not fitted, there is nothing to band")
    idx = [fit.names.index(nm) for nm in shared]
    se = np.array([fit.stderr[nm] for nm in shared])
    if not np.isfinite(se).all():
        raise InputError(f"{[nm for nm, s in zip(shared, se) if not np.isfinite(s)]} are not identifiable "
                         "(std. error inf): their band is unbounded; fix them or measure what identifies them")
    mean = np.array([fit.values[nm] for nm in shared])
    cov = fit.cov[np.ix_(idx, idx)]
    rng = np.random.default_rng(seed)
    x = rng.multivariate_normal(mean, cov, size=n, method="eigh")
    box = fit.inputs.get("bounds", {})
    for j, nm in enumerate(shared):  # a draw outside the fit's search box is no shooter the fit considered
        if nm in box:
            x[:, j] = np.clip(x[:, j], *box[nm])
    at = At.of(range_m, target)
    kw = {k: v for k, v in fit.inputs.get("solve_kw", {}).items() if k != "t_end"}
    rows = np.vstack([mean[None, :], x])
    batch = evaluate({nm: rows[:, j] for j, nm in enumerate(shared)}, fit.params, fit.burst, threads=threads, **kw)
    values = batch.output(output, at)
    return band_of(output, values[0], values[1:], level)


def _statistic(stat: str):
    """The population statistic ``stat`` (mean, sd or pNN, a percentile) of values under
    normalised weights: fn(values, weights)."""
    if stat == "mean":
        return lambda v, w: float(w @ v)
    if stat == "sd":
        def sd(v: np.ndarray, w: np.ndarray) -> float:
            mu = float(w @ v)
            return float(np.sqrt((w @ (v - mu) ** 2) / max(1.0 - float(w @ w), 1e-300)))  # unbiased: 1 - sum w^2
        return sd
    if isinstance(stat, str) and stat.startswith("p"):
        try:
            q = float(stat[1:])
        except ValueError:
            q = -1.0
        if 0 < q < 100:
            def percentile(v: np.ndarray, w: np.ndarray) -> float:
                order = np.argsort(v)
                cum = np.cumsum(w[order]) - 0.5 * w[order]  # the midpoints of each value's weight
                return float(np.interp(q / 100.0, cum / cum[-1], v[order]))
            return percentile
    raise InputError(f"`stat` must be 'mean', 'sd' or 'pNN' (a percentile, e.g. 'p95'), got {stat!r}")


#: Below this effective sample size a replicate's statistic rests on too few of the pool's
#: shooters: that replicate gets its own ``n`` shooters instead.
MIN_ESS = 100


def _regular(p: Any) -> bool:
    """Whether a Gaussian's covariance has a density (no direction of zero variance)."""
    w = np.linalg.eigvalsh(p.cov)
    return bool(w.min() > 1e-12 * max(float(w.max()), 1e-300))


def _log_densities(pops: list, z: np.ndarray) -> np.ndarray:
    """log N(z; mean_j, cov_j) (J, n) of each regular Gaussian of ``pops`` at the points
    ``z`` (n, k) in their log space."""
    out = np.empty((len(pops), z.shape[0]))
    for j, p in enumerate(pops):
        chol = np.linalg.cholesky(p.cov)
        r = np.linalg.solve(chol, (z - p.mean).T)
        out[j] = -0.5 * (r * r).sum(axis=0) - np.log(np.diag(chol)).sum()
    return out


def population_band(population: Any, output: str = "climb_last", params: Any = None, burst: Any = None, *,
                    stat: str = "mean", n: int = 256, level: float = 0.9, seed: Any = 0, range_m: float = 100.0,
                    target: Any = None, threads: Optional[int] = None, pool: Optional[int] = 4096,
                    **solve_kw: Any) -> Band:
    """A population's ``stat`` (mean, sd or pNN) of ``output`` (the output's unit), with
    the band its finite number of fitted shooters gives: the same statistic for each of
    its replicates (bootstrap resamples or posterior draws).

    By default (``pool`` shooters, 4096) the shooters are solved once: ``pool`` drawn from
    the even mixture of the estimate and its replicates, each replicate's statistic then
    the pool's, importance-weighted by that replicate's density over the mixture's (the
    weights are exact, so the statistic is consistent; its error is that of a sample of
    the replicate's effective size, ``Band.ess``, the smallest over the replicates).
    A replicate whose covariance is singular (a bootstrap resample in which the fits' noise
    explains all the spread in some direction) has no density to weight by, and one that
    the pool holds fewer than ``MIN_ESS`` effective shooters of would be noisy: each
    gets its own ``n`` shooters, on uniform draws shared by all such (common random
    numbers); so does every replicate with ``pool=None``, ``(replicates + 1) x n`` solves.
    ``Band.solves`` counts them.

    ``population`` is a :class:`~shoulderfire.inputs.population.Gaussian` with
    replicates (:func:`~shoulderfire.analyses.population_fit.population_from_fits`);
    ``params`` and ``burst`` the nominal shooter for every field it does not vary.
    """
    from scipy.special import logsumexp, ndtri

    from ..inputs.burst import Burst
    from ..inputs.params import model_params
    from ..inputs.population import Gaussian

    if not isinstance(population, Gaussian) or not population.replicates:
        raise InputError("a population band needs the population's own uncertainty: a Gaussian population with "
                         "bootstrap replicates (population_from_fits(..., bootstrap=200))")
    get_output(output)
    level, n, fn = check_level(level), integer("n", n, low=2), _statistic(stat)
    params, burst = model_params(params, None), Burst() if burst is None else burst
    at = At.of(range_m, target)
    pops = [population] + [population.with_moments(m, c) for m, c in population.replicates]
    rng = np.random.default_rng(seed)
    regular = [j for j, p in enumerate(pops) if pool is not None and _regular(p)]
    solve = lambda x: _solved(x, population.names, output, at, params, burst, threads, solve_kw)
    stats: list = [None] * len(pops)
    ess = [0.0] * len(pops)
    failed, solves = 0, 0
    if regular:
        solves = size = integer("pool", pool, low=2 * len(regular))
        # Stratified: an equal share of the pool from each regular component (a deterministic
        # mixture, whose density is the components' mean).
        comp = np.arange(size) % len(regular)
        g = ndtri(np.clip(rng.random((size, population.width)), 1e-300, None))
        z = np.empty_like(g)
        for k, j in enumerate(regular):
            z[comp == k] = pops[j].mean + g[comp == k] @ pops[j]._root().T
        logp = _log_densities([pops[j] for j in regular], z)
        ratio = np.exp(logp - (logsumexp(logp, axis=0) - np.log(len(regular))))  # p_j / q at each shooter
        x = z.copy()
        x[:, list(population.log)] = np.exp(x[:, list(population.log)])
        values, good = solve(x)
        failed += int((~good).sum())
        if good.sum() >= 2:
            for k, j in enumerate(regular):
                w = ratio[k][good] / ratio[k][good].sum()
                stats[j], ess[j] = fn(values[good], w), 1.0 / float(w @ w)
    # Its own n shooters, on uniform draws shared by all such (common random numbers): a
    # replicate without a density (a direction of zero variance), one the pool holds too few
    # of (an effective sample below MIN_ESS), or every one with pool=None.
    own = [j for j in range(len(pops)) if stats[j] is None or ess[j] < MIN_ESS]
    if own:
        u = rng.random((n, population.width))
        values, good = solve(np.vstack([pops[j].draw(u) for j in own]))
        failed += int((~good).sum())
        for i, j in enumerate(own):
            v, ok = values[i * n:(i + 1) * n], good[i * n:(i + 1) * n]
            if ok.sum() < 2:
                raise InputError(f"fewer than two of the {n} shooters of a replicate solved: no {stat} of {output}")
            stats[j], ess[j] = fn(v[ok], np.full(int(ok.sum()), 1.0 / ok.sum())), float(ok.sum())
    if failed:
        warnings.warn(f"{failed} shooters drawn did not solve or have no {output}; each replicate's {stat} is of "
                      "those that did", ParameterWarning, stacklevel=2)
    solves += n * len(own)
    from dataclasses import replace

    return replace(band_of(output, stats[0], np.array(stats[1:]), level), output=f"{stat} of {output}",
                   n_failed=failed, ess=float(min(ess)), solves=int(solves))


def _solved(x: np.ndarray, names: Any, output: str, at: Any, params: Any, burst: Any, threads: Optional[int],
            solve_kw: Dict[str, Any]) -> Any:
    """(output values, whether each solved to a finite one) of the shooters ``x`` (rows)."""
    batch = evaluate({nm: x[:, j] for j, nm in enumerate(names)}, params, burst, threads=threads, **solve_kw)
    values = batch.output(output, at)
    return values, batch.success & np.isfinite(values)
