"""Distributions of shooter variability for Monte Carlo: normal, lognormal and
uniform, each optionally truncated, with parameters given relative to a base value
or absolutely. Sampling is by inverse CDF from uniform draws, so a truncated
distribution costs no rejection loop and stays reproducible."""
from __future__ import annotations

import abc
import dataclasses
import math
from dataclasses import dataclass
from typing import Any, Dict, Mapping, Optional, Type

import numpy as np

from ..util.errors import InputError
from ..util.validation import bounds as check_bounds
from ..util.validation import real, relative_range


def _num(name: str, value: Any, positive: bool = False) -> Optional[float]:
    return None if value is None else real(name, value, positive=positive)


@dataclass(frozen=True)
class Distribution(abc.ABC):
    """Base class: ``resolve(base)`` fixes the parameters, ``ppf(u)`` maps U(0, 1)."""

    low: Optional[float] = None
    high: Optional[float] = None

    def _check_truncation(self) -> None:
        lo, hi = _num("low", self.low), _num("high", self.high)
        if lo is not None and hi is not None and not lo < hi:
            raise InputError(f"truncation needs low < high, got low={lo}, high={hi}")

    @abc.abstractmethod
    def resolve(self, base: float) -> "Distribution":
        """A copy with every parameter fixed, given the field's base value."""

    @abc.abstractmethod
    def ppf(self, u: np.ndarray) -> np.ndarray:
        """Inverse CDF of the resolved distribution at u in [0, 1)."""

    def as_spec(self) -> Dict[str, Any]:
        """The mapping form (``{"dist": "normal", "rel_sd": 0.1}``) that
        :func:`~shoulderfire.inputs.distributions.from_spec` reads back to this
        distribution: what a result file records."""
        kind = next(k for k, c in KINDS.items() if c is type(self))
        return {"dist": kind, **{k: v for k, v in vars(self).items() if v is not None}}

    def __str__(self) -> str:
        kind = next(k for k, c in KINDS.items() if c is type(self))
        parts = [f"{k}={v:.6g}" for k, v in vars(self).items() if v is not None]
        return f"{kind}({', '.join(parts)})"


def _truncated_normal_ppf(u: np.ndarray, mu: float, sigma: float, lo: float, hi: float) -> np.ndarray:
    from scipy.special import ndtr, ndtri  # here, so `import shoulderfire` stays light

    a = ndtr((lo - mu) / sigma) if lo > -math.inf else 0.0
    b = ndtr((hi - mu) / sigma) if hi < math.inf else 1.0
    if not b > a:
        raise InputError(f"the truncation [{lo}, {hi}] holds no probability mass")
    z = ndtri(a + u * (b - a))
    return np.clip(mu + sigma * z, lo, hi)


@dataclass(frozen=True)
class Normal(Distribution):
    """Normal with mean ``mean`` (default: the base value) and sd ``sd`` or
    ``rel_sd * |mean|``; truncated to [low, high] when given (units of the field)."""

    mean: Optional[float] = None
    sd: Optional[float] = None
    rel_sd: Optional[float] = None

    def resolve(self, base: float) -> "Normal":
        self._check_truncation()
        mean = real("mean", self.mean) if self.mean is not None else base
        if (self.sd is None) == (self.rel_sd is None):
            raise InputError("normal: give exactly one of `sd` and `rel_sd`")
        sd = real("sd", self.sd, positive=True) if self.sd is not None else \
            real("rel_sd", self.rel_sd, positive=True) * abs(mean)
        if not (sd > 0 and math.isfinite(sd)):
            raise InputError(f"normal: the sd must be finite and > 0 (rel_sd of a zero mean, or an overflow?), "
                             f"got {sd}")
        return Normal(low=self.low, high=self.high, mean=mean, sd=sd)

    def ppf(self, u):
        assert self.mean is not None and self.sd is not None, "resolve() first"
        lo = -math.inf if self.low is None else self.low
        hi = math.inf if self.high is None else self.high
        return _truncated_normal_ppf(u, self.mean, self.sd, lo, hi)


@dataclass(frozen=True)
class LogNormal(Distribution):
    """Lognormal given by the mean and sd *of the variable* (not of its log): mean
    defaults to the base value, sd is ``sd`` or ``rel_sd * mean``. Always > 0."""

    mean: Optional[float] = None
    sd: Optional[float] = None
    rel_sd: Optional[float] = None

    def resolve(self, base: float) -> "LogNormal":
        self._check_truncation()
        mean = real("mean", self.mean, positive=True) if self.mean is not None else base
        if not mean > 0:
            raise InputError(f"lognormal: the mean must be > 0, got {mean}")
        if (self.sd is None) == (self.rel_sd is None):
            raise InputError("lognormal: give exactly one of `sd` and `rel_sd`")
        sd = real("sd", self.sd, positive=True) if self.sd is not None else \
            real("rel_sd", self.rel_sd, positive=True) * mean
        if not math.isfinite(sd):
            raise InputError(f"lognormal: the sd overflows ({self.rel_sd} x {mean})")
        return LogNormal(low=self.low, high=self.high, mean=mean, sd=sd)

    @property
    def log_params(self):
        assert self.mean is not None and self.sd is not None, "resolve() first"
        r = self.sd / self.mean
        s2 = math.log1p(r * r) if r < 1e150 else 2.0 * math.log(r)  # r * r would overflow
        return math.log(self.mean) - 0.5 * s2, math.sqrt(s2)

    def ppf(self, u):
        mu, sigma = self.log_params
        lo = -math.inf if self.low is None or self.low <= 0 else math.log(self.low)
        hi = math.inf if self.high is None else (math.log(self.high) if self.high > 0 else -math.inf)
        return np.exp(_truncated_normal_ppf(u, mu, sigma, lo, hi))


@dataclass(frozen=True)
class Uniform(Distribution):
    """Uniform on [low, high] (units of the field), or base x (1 -+ ``rel``)."""

    rel: Optional[float] = None

    def resolve(self, base: float) -> "Uniform":
        if self.rel is not None:
            if self.low is not None or self.high is not None:
                raise InputError("uniform: give either `rel` or `low` and `high`, not both")
            lo, hi = relative_range("uniform rel", base, real("rel", self.rel, positive=True))
            return Uniform(low=lo, high=hi)
        if self.low is None or self.high is None:
            raise InputError("uniform: give `low` and `high`, or `rel`")
        lo, hi = check_bounds("uniform (low, high)", (self.low, self.high))
        return Uniform(low=lo, high=hi)

    def ppf(self, u):
        assert self.low is not None and self.high is not None, "resolve() first"
        return self.low + u * (self.high - self.low)


KINDS: Dict[str, Type[Distribution]] = {"normal": Normal, "lognormal": LogNormal, "uniform": Uniform}


def from_spec(spec: Any, name: str = "?") -> Distribution:
    """A Distribution from itself, a mapping ``{"dist": "normal", "rel_sd": 0.1}``
    (TOML form) or a string ``"normal:rel_sd=0.1,low=0"`` (command-line form)."""
    if isinstance(spec, Distribution):
        return spec
    if isinstance(spec, str):
        kind, _, rest = spec.partition(":")
        kw = {}
        for item in filter(None, rest.split(",")):
            key, eq, val = item.partition("=")
            if not eq:
                raise InputError(f"distribution of `{name}`: expected key=value, got {item!r}")
            try:
                kw[key.strip()] = float(val)
            except ValueError:
                raise InputError(f"distribution of `{name}`: {key.strip()}={val!r} is not a number") from None
        spec = {"dist": kind.strip(), **kw}
    if not isinstance(spec, Mapping):
        raise InputError(f"distribution of `{name}` must be a Distribution, a mapping or a string, got {spec!r}")
    spec = dict(spec)
    kind = spec.pop("dist", None)
    if kind not in KINDS:
        raise InputError(f"distribution of `{name}`: `dist` must be one of {sorted(KINDS)}, got {kind!r}")
    cls = KINDS[kind]
    allowed = {f.name for f in dataclasses.fields(cls)}
    unknown = sorted(set(spec) - allowed)
    if unknown:
        raise InputError(f"distribution of `{name}` ({kind}): unknown key(s) {unknown}; allowed {sorted(allowed)}")
    return cls(**spec)
