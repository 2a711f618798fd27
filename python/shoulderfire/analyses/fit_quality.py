"""Does a fit describe its data, and which of two models do the data support?

- the chi-square of the residuals against the noise the user states (per degree of
  freedom, and its p-value), which only a stated noise makes testable;
- the runs test of each channel's residual signs (Wald and Wolfowitz), and their lag-1
  autocorrelation: white sensor noise changes sign about every other sample, a model that
  cannot describe the data leaves long runs;
- the likelihood-ratio test of nested fits and the information criteria (AIC, BIC).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Dict, List, Mapping, Sequence, Tuple

import numpy as np

from ..util._repr import ShortRepr
from ..util.errors import InputError, InputTypeError

#: A channel whose runs-test z is below this leaves systematic residuals: under white
#: noise z is standard normal, so -4 is a false alarm in about 3 in 10^5 channels.
RUNS_Z = -4.0
#: Residuals below this fraction of a channel's RMS are the solver's, not the model's
#: (noise-free synthetic data): their runs say nothing about the model.
NEGLIGIBLE = 1e-4
#: A fit with stated noise whose chi-square p-value is below this does not describe the data.
CHI2_P = 1e-3
#: Correlations above this in magnitude mark a pair the data cannot tell apart.
CORRELATED = 0.95


def runs_z(r: np.ndarray) -> float:
    """The Wald-Wolfowitz runs test's z of the signs of ``r`` (exact zeros dropped):
    (runs - expected) / sd; very negative when the residuals are systematic."""
    s = np.sign(r[r != 0])
    n_pos, n_neg = int((s > 0).sum()), int((s < 0).sum())
    n = n_pos + n_neg
    if n_pos == 0 or n_neg == 0 or n < 3:
        return -math.inf if n >= 3 else math.nan
    runs = 1 + int((s[1:] != s[:-1]).sum())
    mean = 1 + 2 * n_pos * n_neg / n
    var = 2 * n_pos * n_neg * (2 * n_pos * n_neg - n) / (n * n * (n - 1))
    return (runs - mean) / math.sqrt(var) if var > 0 else math.nan


def lag1(r: np.ndarray) -> float:
    """The residuals' lag-1 autocorrelation (about 0 for white noise, near 1 for a drift)."""
    d = r - r.mean()
    den = float(d @ d)
    return float(d[1:] @ d[:-1]) / den if den > 0 else math.nan


@dataclass(frozen=True, repr=False)
class Quality(ShortRepr):
    """The goodness of fit.

    Attributes
    ----------
    chi2 : float
        The weighted residual sum of squares (a chi-square when the noise was stated).
    dof : int
        Degrees of freedom, samples minus fitted values.
    p_value : float or None
        P(chi-square >= chi2) under the stated noise; None without a stated noise.
    reduced : dict channel -> float
        Each channel's weighted RSS per sample (about 1 when the model and the stated
        noise describe it; without a stated noise, relative to the default weights).
    runs : dict channel -> float
        The runs test's z of each channel's residuals.
    lag1 : dict channel -> float
        Each channel's residual lag-1 autocorrelation.
    stated_noise : bool
    """

    chi2: float
    dof: int
    p_value: Any
    reduced: Dict[str, float]
    runs: Dict[str, float]
    lag1: Dict[str, float]
    stated_noise: bool
    #: Channels whose residuals are below NEGLIGIBLE of their RMS (not tested for runs).
    negligible: Tuple[str, ...] = ()

    @property
    def systematic(self) -> List[str]:
        """The channels whose residuals are systematic (runs test z below RUNS_Z) and not
        negligible."""
        return [c for c, z in self.runs.items() if z < RUNS_Z and c not in self.negligible]

    @property
    def rejected(self) -> bool:
        """True when the stated noise cannot explain the residuals (p below CHI2_P)."""
        return self.p_value is not None and self.p_value < CHI2_P

    def problems(self) -> List[str]:
        """What the tests say is wrong, one sentence each (empty when nothing is)."""
        out = []
        if self.rejected:
            worst = sorted(self.reduced.items(), key=lambda kv: -kv[1])
            out.append(f"chi-square {self.chi2:.4g} on {self.dof} degrees of freedom ({self.chi2 / self.dof:.3g} "
                       f"per degree, p = {self.p_value:.2g}): the stated noise cannot explain the residuals ("
                       + ", ".join(f"{c} {v:.3g} x the noise variance" for c, v in worst) + ")")
        for c in self.systematic:
            out.append(f"{c}: systematic residuals (runs test z = {self.runs[c]:.1f}, lag-1 autocorrelation "
                       f"{self.lag1[c]:.2f}): the model does not describe this channel")
        return out

    def lines(self) -> List[str]:
        if self.stated_noise:
            head = (f"  goodness of fit: chi-square {self.chi2:.4g} on {self.dof} degrees of freedom "
                    f"({self.chi2 / max(self.dof, 1):.3g} per degree, p = {self.p_value:.3g}) against the stated noise")
        else:
            head = ("  goodness of fit: not testable without the sensors' noise (give noise=..., CLI --noise "
                    "CHANNEL=SD); the standard errors come from the residuals")
        runs = "  runs test z: " + ", ".join(f"{c} {z:.1f}" + (" (residual negligible)" if c in self.negligible
                                                                else "") for c, z in self.runs.items()) + \
            f" (systematic below {RUNS_Z:g})"
        return [head, runs]

    def to_dict(self) -> Dict[str, Any]:
        return {"chi2": self.chi2, "dof": self.dof, "p_value": self.p_value, "reduced_chi2": self.reduced,
                "runs_z": self.runs, "lag1": self.lag1, "stated_noise": self.stated_noise,
                "systematic": self.systematic}


def quality(residuals: Mapping[str, np.ndarray], weights: Mapping[str, float], k: int, stated: bool,
            data_rms: Mapping[str, float]) -> Quality:
    """The goodness of fit of the unweighted ``residuals`` (model - data, per channel,
    the trials one after the other) with ``k`` fitted values; ``data_rms`` is each
    channel's RMS (what makes a residual negligible)."""
    from scipy.stats import chi2 as chi2_dist

    wr = {c: weights[c] * r for c, r in residuals.items()}
    total = float(sum(float(v @ v) for v in wr.values()))
    m = sum(v.size for v in wr.values())
    dof = max(m - k, 1)
    p = float(chi2_dist.sf(total, dof)) if stated else None
    return Quality(chi2=total, dof=dof, p_value=p, reduced={c: float(v @ v) / v.size for c, v in wr.items()},
                   runs={c: runs_z(r) for c, r in residuals.items()}, lag1={c: lag1(r) for c, r in residuals.items()},
                   stated_noise=stated, negligible=tuple(
                       c for c, r in residuals.items() if np.sqrt(np.mean(r ** 2)) <= NEGLIGIBLE * data_rms[c]))


def correlated_pairs(names: Sequence[str], corr: np.ndarray, limit: float = CORRELATED
                     ) -> List[Tuple[str, str, float]]:
    """(a, b, r) for each pair of estimates correlated above ``limit`` in magnitude."""
    out = []
    for i in range(len(names)):
        for j in range(i + 1, len(names)):
            r = float(corr[i, j])
            if math.isfinite(r) and abs(r) > limit:
                out.append((names[i], names[j], r))
    return sorted(out, key=lambda p: -abs(p[2]))


def at_bounds(names: Sequence[str], x: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> Dict[str, str]:
    """name -> "low" / "high" for each estimate that ended on a bound of its search (its
    standard error then describes a constrained fit, not the data)."""
    tol = 1e-6 * (hi - lo)
    return {n: ("low" if x[i] - lo[i] <= tol[i] else "high") for i, n in enumerate(names)
            if x[i] - lo[i] <= tol[i] or hi[i] - x[i] <= tol[i]}


@dataclass(frozen=True, repr=False)
class ModelComparison(ShortRepr):
    """Fits of one data set by competing models, by information criteria and, for nested
    models, the likelihood-ratio test.

    Attributes
    ----------
    labels : tuple of str
    k : dict label -> int
        Fitted values of each model.
    neg2loglik : dict label -> float
        -2 log likelihood up to a constant shared by all: the chi-square with a stated
        noise, else m log(RSS / m) with the noise estimated from the residuals.
    aic, bic : dict label -> float
    lr : list of (smaller, larger, statistic, df, p)
        The likelihood-ratio test of each nested pair.
    preferred : str
        The model the data support: the lowest BIC.
    fails : dict label -> bool
        Whether each model fails its own goodness of fit (the chi-square against the stated
        noise, or systematic residuals): the support is relative, and says nothing when
        every model fails.
    """

    labels: Tuple[str, ...]
    k: Dict[str, int]
    neg2loglik: Dict[str, float]
    aic: Dict[str, float]
    bic: Dict[str, float]
    lr: List[Tuple[str, str, float, int, float]]
    preferred: str
    fails: Dict[str, bool] = field(default_factory=dict)

    @property
    def none_fits(self) -> bool:
        """True when every model compared fails its goodness of fit."""
        return bool(self.fails) and all(self.fails.values())

    def _repr_items(self) -> list:
        return [("preferred", self.preferred), ("BIC", ", ".join(f"{k} {v:.1f}" for k, v in self.bic.items()))]

    def report(self) -> str:
        lines = ["Model comparison (the same data)", "",
                 f"  {'model':<16}{'k':>4}{'-2 log L':>14}{'AIC':>14}{'BIC':>14}"]
        lines += [f"  {m:<16}{self.k[m]:>4}{self.neg2loglik[m]:>14.2f}{self.aic[m]:>14.2f}{self.bic[m]:>14.2f}"
                  for m in self.labels]
        for small, large, stat, df, p in self.lr:
            lines.append(f"  likelihood ratio, {small} within {large}: {stat:.4g} on {df} df, p = {p:.3g}")
        if self.none_fits:
            lines.append(f"  the data support: {self.preferred} (lowest BIC), but neither model fits: each fails its "
                         "goodness of fit (chi-square or runs test), so the support is only relative; fit the aim "
                         "control's delay too (tau_c) or find what the models lack")
        else:
            failing = [m for m in self.labels if self.fails.get(m)]
            note = f"; {', '.join(failing)} fails its goodness of fit" if failing else ""
            lines.append(f"  the data support: {self.preferred} (lowest BIC){note}")
        return "\n".join(lines)

    def to_dict(self) -> Dict[str, Any]:
        return {"k": self.k, "neg2loglik": self.neg2loglik, "aic": self.aic, "bic": self.bic,
                "lr": [dict(zip(("smaller", "larger", "statistic", "df", "p"), t)) for t in self.lr],
                "preferred": self.preferred, "fails": self.fails, "none_fits": self.none_fits}


def compare_models(fits: Mapping[str, Any]) -> ModelComparison:
    """Compare fits of the same data by competing models: ``{"passive": fit_a, "trained":
    fit_b}`` (:class:`~shoulderfire.analyses.calibration.CalibrationResult`). A pair whose
    fitted names nest (one's are among the other's) also gets the likelihood-ratio test;
    a nesting on a bound (gains of 0 for the passive shooter) makes its p-value
    conservative."""
    from scipy.stats import chi2 as chi2_dist

    if not isinstance(fits, Mapping) or len(fits) < 2:
        raise InputTypeError("`fits` must map two or more labels to CalibrationResult fits of the same data")
    labels = tuple(str(k) for k in fits)
    items = list(fits.values())
    first = items[0]
    for lab, f in zip(labels, items):
        if not hasattr(f, "quality"):
            raise InputTypeError(f"`fits[{lab!r}]` is a {type(f).__name__}, not a CalibrationResult")
        if not _same_data(first, f):
            raise InputError(f"`fits[{lab!r}]` was fitted to other data (or other weights) than "
                             f"`fits[{labels[0]!r}]`: models compare only on the same data")
    m = first.quality.dof + len(first.names)
    n2ll = {lab: (f.quality.chi2 if f.quality.stated_noise else m * math.log(f.quality.chi2 / m))
            for lab, f in zip(labels, items)}
    k = {lab: len(f.names) for lab, f in zip(labels, items)}
    aic = {lab: n2ll[lab] + 2 * k[lab] for lab in labels}
    bic = {lab: n2ll[lab] + k[lab] * math.log(m) for lab in labels}
    lr = []
    for a, fa in zip(labels, items):
        for b, fb in zip(labels, items):
            if k[a] < k[b] and set(fa.names) <= set(fb.names):
                stat = max(n2ll[a] - n2ll[b], 0.0)
                lr.append((a, b, stat, k[b] - k[a], float(chi2_dist.sf(stat, k[b] - k[a]))))
    fails = {lab: bool(f.quality.rejected or f.quality.systematic) for lab, f in zip(labels, items)}
    return ModelComparison(labels=labels, k=k, neg2loglik=n2ll, aic=aic, bic=bic, lr=lr,
                           preferred=min(labels, key=lambda lab: bic[lab]), fails=fails)


def _same_data(a: Any, b: Any) -> bool:
    if len(a.trials) != len(b.trials) or a.weights != b.weights:
        return False
    return all(set(da) == set(db) and all(np.array_equal(da[c], db[c]) for c in da)
               for da, db in zip(a.trials, b.trials))
