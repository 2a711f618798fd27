"""How often a population's intervals hold the truth: repeated synthetic cohorts.

Each cohort draws ``shooters`` shooters from a known lognormal population (its log mean,
sds and correlations given), fits each with its own noise (each estimate off its shooter by
a normal error in log space of sd ``fit_sd``, whose covariance the fit reports), builds the
population (:func:`~shoulderfire.analyses.population_fit.population_from_estimates`) and
reads its central ``level`` intervals of every mean, sd and correlation from its replicates
(the bootstrap's resamples or the posterior's draws). The coverage is the share of cohorts
whose interval holds the truth, per kind of quantity, with its binomial standard error.
No solve is needed: the fits' noise is drawn as a fit reports it.
"""
from __future__ import annotations

import math
import warnings
from dataclasses import dataclass
from typing import Any, Dict, Sequence

import numpy as np

from ..util.errors import InputError
from ..util.validation import float_array, integer

#: The study's default truth: four fields in log space, two correlated pairs.
NAMES = ("K1", "C1", "K2", "C2")
LOG_MEAN = tuple(math.log(v) for v in (2000.0, 300.0, 60.0, 65.0))
SD = (0.2, 0.15, 0.3, 0.2)
CORR = ((1.0, -0.7, 0.0, 0.0), (-0.7, 1.0, 0.0, 0.0), (0.0, 0.0, 1.0, 0.4), (0.0, 0.0, 0.4, 1.0))


@dataclass(frozen=True)
class Coverage:
    """The coverage of a population's ``level`` intervals over ``cohorts`` cohorts of
    ``shooters`` shooters by ``method``: the share (0-1) of intervals that held the truth,
    for the means, the sds and the correlations, each pooled over its fields (pairs), and
    the binomial standard error of each share (over the cohorts, per field)."""

    method: str
    shooters: int
    cohorts: int
    level: float
    mean: float
    sd: float
    r: float
    se: Dict[str, float]

    def row(self) -> Dict[str, Any]:
        return {"shooters": self.shooters, "method": self.method, "cohorts": self.cohorts, "mean": self.mean,
                "sd": self.sd, "r": self.r}


def _intervals(reps: Sequence[Any], level: float) -> Dict[str, np.ndarray]:
    """(low, high) of each mean, sd and correlation over the replicates (mean, cov)."""
    mus = np.array([r[0] for r in reps])
    covs = np.array([r[1] for r in reps])
    sds = np.sqrt(np.clip(np.diagonal(covs, axis1=1, axis2=2), 0.0, None))
    with np.errstate(invalid="ignore", divide="ignore"):
        rs = covs / (sds[:, :, None] * sds[:, None, :])
    iu = np.triu_indices(mus.shape[1], 1)
    q = [(1 - level) / 2, (1 + level) / 2]
    return {"mean": np.nanquantile(mus, q, axis=0), "sd": np.nanquantile(sds, q, axis=0),
            "r": np.nanquantile(rs[:, iu[0], iu[1]], q, axis=0)}


def coverage_study(shooters: int = 12, cohorts: int = 100, *, method: str = "bootstrap", replicates: int = 200,
                   level: float = 0.9, fit_sd: float = 0.05, log_mean: Sequence[float] = LOG_MEAN,
                   sd: Sequence[float] = SD, corr: Any = CORR, seed: int = 0, progress: bool = False) -> Coverage:
    """The coverage of ``method``'s (``"bootstrap"`` or ``"bayes"``) ``level`` intervals
    over ``cohorts`` synthetic cohorts of ``shooters`` shooters, each with ``replicates``
    replicates; the truth's log means, sds (log space) and correlations as given
    (default: ``NAMES`` with ``LOG_MEAN``, ``SD``, ``CORR``), each fit's
    error ``fit_sd`` in log space."""
    from .population_fit import PopulationWarning, population_from_estimates

    mu = float_array("log_mean", log_mean, 1)
    s = float_array("sd", sd, 1)
    r = float_array("corr", corr, 2)
    k = mu.size
    if s.shape != (k,) or r.shape != (k, k):
        raise InputError(f"log_mean, sd and corr must be ({k},), ({k},) and ({k}, {k}); got {s.shape} and {r.shape}")
    n_sh, n_co = integer("shooters", shooters, low=k + 1), integer("cohorts", cohorts, low=1)
    if not 0 < level < 1:
        raise InputError(f"`level` must be in (0, 1), got {level!r}", field="level")
    truth_cov = r * np.outer(s, s)
    names = NAMES if k == len(NAMES) else tuple(f"x{j}" for j in range(k))
    iu = np.triu_indices(k, 1)
    truth = {"mean": mu, "sd": s, "r": r[iu]}
    hits = {q: np.zeros(v.size) for q, v in truth.items()}
    rng = np.random.default_rng(seed)
    from ..util.progress import bar as progress_bar

    with progress_bar(progress, n_co, f"coverage ({method}, {n_sh} shooters)", unit="cohort") as bar:
        for c in range(n_co):
            z = mu + rng.multivariate_normal(np.zeros(k), truth_cov, n_sh)
            est = np.exp(z + rng.normal(0.0, fit_sd, z.shape))
            covs = np.array([np.diag((fit_sd * e) ** 2) for e in est])  # the delta method's, as a fit reports
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", PopulationWarning)
                pop = population_from_estimates(names, est, covs, bootstrap=replicates, seed=seed * 100_003 + c,
                                                method=method)
            for q, (lo, hi) in _intervals(pop.replicates, level).items():
                hits[q] += (lo <= truth[q]) & (truth[q] <= hi)
            bar.update(1)
    share = {q: float(h.mean() / n_co) for q, h in hits.items()}
    se = {q: math.sqrt(max(p * (1 - p), 1e-12) / n_co) for q, p in share.items()}
    return Coverage(method=method, shooters=n_sh, cohorts=n_co, level=level, mean=share["mean"], sd=share["sd"],
                    r=share["r"], se=se)
