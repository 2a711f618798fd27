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

    def _repr_items(self) -> list:
        return [("value", f"{self.value:.6g} {self.unit}"),
                (f"{100 * self.level:g} % band", f"{self.low:.6g} to {self.high:.6g} {self.unit}")]

    def to_dict(self) -> Dict[str, Any]:
        return {"output": self.output, "unit": self.unit, "value": self.value, "low": self.low, "high": self.high,
                "level": self.level, "n": int(self.draws.size), "n_failed": self.n_failed}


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
    """The population statistic ``stat``: mean, sd or pNN (a percentile)."""
    if stat == "mean":
        return lambda v: float(np.mean(v))
    if stat == "sd":
        return lambda v: float(np.std(v, ddof=1))
    if isinstance(stat, str) and stat.startswith("p"):
        try:
            q = float(stat[1:])
        except ValueError:
            q = -1.0
        if 0 < q < 100:
            return lambda v: float(np.percentile(v, q))
    raise InputError(f"`stat` must be 'mean', 'sd' or 'pNN' (a percentile, e.g. 'p95'), got {stat!r}")


def population_band(population: Any, output: str = "climb_last", params: Any = None, burst: Any = None, *,
                    stat: str = "mean", n: int = 256, level: float = 0.9, seed: Any = 0, range_m: float = 100.0,
                    target: Any = None, threads: Optional[int] = None, **solve_kw: Any) -> Band:
    """A population's ``stat`` (mean, sd or pNN) of ``output`` over ``n`` shooters, with
    the band its finite number of fitted shooters gives: the same statistic for each of
    its bootstrap replicates (the same uniform draws for each: common random numbers).

    ``population`` is a :class:`~shoulderfire.inputs.population.Gaussian` with
    replicates (:func:`~shoulderfire.analyses.population_fit.population_from_fits`);
    ``params`` and ``burst`` the nominal shooter for every field it does not vary.
    """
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
    u = np.random.default_rng(seed).random((n, population.width))
    pops = [population] + [population.with_moments(m, c) for m, c in population.replicates]
    x = np.vstack([p.draw(u) for p in pops])
    batch = evaluate({nm: x[:, j] for j, nm in enumerate(population.names)}, params, burst, threads=threads,
                     **solve_kw)
    values = batch.output(output, at).reshape(len(pops), n)
    ok = batch.success.reshape(len(pops), n) & np.isfinite(values)
    if (ok.sum(axis=1) < 2).any():
        raise InputError(f"fewer than two of the {n} shooters of a replicate solved: no {stat} of {output}")
    stats = np.array([fn(v[good]) for v, good in zip(values, ok)])
    failed = int((~ok).sum())
    if failed:
        warnings.warn(f"{failed} of the {ok.size} shooters drawn (over {len(pops)} replicates) did not solve or "
                      f"have no {output}; each replicate's {stat} is of those that did", ParameterWarning,
                      stacklevel=2)
    from dataclasses import replace

    return replace(band_of(output, stats[0], stats[1:], level), output=f"{stat} of {output}", n_failed=failed)
