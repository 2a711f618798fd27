"""Shooter populations: the joint distribution of the fields a population varies.

Every population maps uniform draws ``u`` (rows, :attr:`Population.width`) to fields
(rows, len(names)), so that the Monte Carlo's draws stay reproducible block by block
whoever draws them, and two analyses on the same seed see the same shooters:

- :class:`Independent`: one marginal per field (what ``dists={...}`` gives);
- :class:`Gaussian`: a multivariate normal, in log space for the fields it marks ``log``
  (a multivariate lognormal there), correlations included;
- :class:`Empirical`: the rows of a table (fitted shooters, say), resampled;
- :class:`Mixture`: populations with weights (two thirds passive, one third trained).
  A field one component does not vary takes the nominal shooter's value in it.

A population is written to JSON and read back (:meth:`Population.save`, :func:`load`).
"""
from __future__ import annotations

import abc
import json
import math
import os
from dataclasses import dataclass, field
from typing import Any, Dict, List, Mapping, Sequence, Tuple

import numpy as np

from ..util.errors import InputError, InputTypeError
from ..util.validation import float_array, real
from .distributions import Distribution
from .distributions import from_spec as distribution

#: The file's format tag and version.
FORMAT = "shoulderfire-population"
VERSION = 1


class Population(abc.ABC):
    """The joint distribution of the fields ``names`` (units of the fields)."""

    names: Tuple[str, ...]

    @property
    @abc.abstractmethod
    def width(self) -> int:
        """How many uniform draws one shooter takes."""

    @abc.abstractmethod
    def draw(self, u: np.ndarray) -> np.ndarray:
        """The fields (rows, len(names)) of uniform draws ``u`` (rows, width) in [0, 1)."""

    @abc.abstractmethod
    def as_spec(self) -> Dict[str, Any]:
        """The mapping :func:`from_spec` reads back (JSON-able)."""

    def __eq__(self, other: object) -> bool:
        """Equal populations draw the same: the same kind and the same spec (their arrays
        compared by value, so that ``load(path) == pop`` is a plain bool)."""
        if not isinstance(other, Population):
            return NotImplemented
        return type(self) is type(other) and self.as_spec() == other.as_spec()

    def __hash__(self) -> int:
        return hash(json.dumps(self.as_spec(), sort_keys=True, default=str))

    def resolve(self, base: Mapping[str, float]) -> "Population":
        """A copy with every relative parameter fixed by the fields' ``base`` values."""
        return self

    @property
    def independent(self) -> bool:
        """True when the fields are independent (what variance-based indices assume)."""
        return False

    def sample(self, n: int, seed: Any = None) -> Dict[str, np.ndarray]:
        """``n`` shooters: name -> (n,) values."""
        u = np.random.default_rng(seed).random((int(n), self.width))
        x = self.draw(u)
        return {nm: x[:, j] for j, nm in enumerate(self.names)}

    def quantile_box(self, q: float = 1e-3, n: int = 4096) -> Dict[str, Tuple[float, float]]:
        """Each field's (q, 1 - q) quantiles, from ``n`` fixed draws (for the plausible check)."""
        x = self.draw(np.random.default_rng(12345).random((n, self.width)))
        with np.errstate(invalid="ignore"):  # a field at inf (no torque limit): inf - inf in the interpolation
            lo, hi = np.quantile(x, [q, 1 - q], axis=0)
        return {nm: (float(a), float(b)) for nm, a, b in zip(self.names, lo, hi)}

    def save(self, path: Any) -> None:
        """Write the population to a JSON file (:func:`load` reads it back)."""
        from ..util._io import write_text

        write_text(os.fspath(path), json.dumps({"format": FORMAT, "version": VERSION, **self.as_spec()}, indent=2)
                   + "\n")

    def describe(self) -> str:
        return f"{type(self).__name__.lower()} population of {', '.join(self.names)}"


def _names(names: Any, what: str) -> Tuple[str, ...]:
    if isinstance(names, str) or not all(isinstance(n, str) for n in names):
        raise InputTypeError(f"`{what}` must be a sequence of field names")
    names = tuple(names)
    if not names or len(set(names)) != len(names):
        raise InputError(f"`{what}` must name each field once, got {list(names)}")
    return names


@dataclass(frozen=True, eq=False)
class Independent(Population):
    """One marginal :class:`~shoulderfire.inputs.distributions.Distribution` per field."""

    dists: Mapping[str, Any]

    def __post_init__(self) -> None:
        if not isinstance(self.dists, Mapping) or not self.dists:
            raise InputError("`dists` must be a non-empty mapping of field name -> distribution")
        object.__setattr__(self, "dists", {str(k): distribution(v, str(k)) for k, v in self.dists.items()})
        object.__setattr__(self, "names", tuple(self.dists))

    @property
    def width(self) -> int:
        return len(self.names)

    @property
    def independent(self) -> bool:
        return True

    def resolve(self, base: Mapping[str, float]) -> "Independent":
        return Independent({nm: d.resolve(base[nm]) for nm, d in self.dists.items()})

    def draw(self, u: np.ndarray) -> np.ndarray:
        return np.column_stack([d.ppf(u[:, j]) for j, d in enumerate(self.dists.values())])

    def quantile_box(self, q: float = 1e-3, n: int = 4096) -> Dict[str, Tuple[float, float]]:
        """Each marginal's own (q, 1 - q) quantiles, exactly (no draws)."""
        return {nm: (float(d.ppf(np.array([q]))[0]), float(d.ppf(np.array([1 - q]))[0]))
                for nm, d in self.dists.items()}

    def as_spec(self) -> Dict[str, Any]:
        return {"kind": "independent", "dists": {nm: d.as_spec() for nm, d in self.dists.items()}}

    def describe(self) -> str:
        return ", ".join(f"{k} ~ {v}" for k, v in self.dists.items())


@dataclass(frozen=True, eq=False)
class Gaussian(Population):
    """A multivariate normal of ``names`` with ``mean`` and ``cov``, in log space for
    the fields whose ``log`` flag is set (their mean and covariance are then of the
    natural log of the field: a multivariate lognormal in the field itself).

    ``replicates`` optionally holds (mean, cov) pairs of the same form: the population's
    own uncertainty (its bootstrap over shooters), which bands its predictions.
    """

    names: Tuple[str, ...]
    mean: np.ndarray
    cov: np.ndarray
    log: Tuple[bool, ...] = ()
    replicates: Tuple[Tuple[np.ndarray, np.ndarray], ...] = field(default=(), repr=False, compare=False)
    #: How it was made, when it was built from fits: the method, the replicates, the seed,
    #: the prior, the fits (their files' SHA-256) and the flagged fits admitted by name.
    provenance: Mapping[str, Any] = field(default_factory=dict, repr=False, compare=False)

    def __post_init__(self) -> None:
        names = _names(self.names, "names")
        k = len(names)
        mean = float_array("mean", self.mean, 1)
        cov = float_array("cov", self.cov, 2)
        log = tuple(bool(v) for v in self.log) if len(self.log) else (False,) * k
        if mean.shape != (k,) or cov.shape != (k, k) or len(log) != k:
            raise InputError(f"a Gaussian population of {k} fields needs a mean ({k},), a cov ({k}, {k}) and {k} "
                             f"log flags, got {mean.shape}, {cov.shape} and {len(log)}")
        if not (np.isfinite(mean).all() and np.isfinite(cov).all()):
            raise InputError("a Gaussian population's mean and cov must be finite")
        if not np.allclose(cov, cov.T, rtol=1e-9, atol=1e-15 * max(1.0, float(np.abs(cov).max()))):
            raise InputError("a Gaussian population's cov must be symmetric")
        w = np.linalg.eigvalsh(0.5 * (cov + cov.T))
        if w.min() < -1e-10 * max(w.max(), 0.0):
            raise InputError(f"a Gaussian population's cov must be positive semi-definite (eigenvalue {w.min():.3g})")
        object.__setattr__(self, "names", names)
        object.__setattr__(self, "mean", mean)
        object.__setattr__(self, "cov", 0.5 * (cov + cov.T))
        object.__setattr__(self, "log", log)

    @property
    def width(self) -> int:
        return len(self.names)

    @property
    def independent(self) -> bool:
        return bool(np.count_nonzero(self.cov - np.diag(np.diag(self.cov))) == 0)

    @property
    def corr(self) -> np.ndarray:
        sd = np.sqrt(np.diag(self.cov))
        with np.errstate(invalid="ignore", divide="ignore"):
            return self.cov / np.outer(sd, sd)

    def _root(self) -> np.ndarray:
        """A matrix square root R with R R^T = cov (eigen, so a singular cov is fine)."""
        w, v = np.linalg.eigh(self.cov)
        return v * np.sqrt(np.clip(w, 0.0, None))

    def draw(self, u: np.ndarray) -> np.ndarray:
        from scipy.special import ndtri

        z = ndtri(np.clip(u, 1e-300, None))
        x = self.mean + z @ self._root().T
        x[:, list(self.log)] = np.exp(x[:, list(self.log)])
        return x

    def marginals(self) -> Independent:
        """The same marginals without the correlations (normal, lognormal where log)."""
        from .distributions import LogNormal, Normal

        dists: Dict[str, Distribution] = {}
        for j, nm in enumerate(self.names):
            mu, var = float(self.mean[j]), float(self.cov[j, j])
            if self.log[j]:
                m = math.exp(mu + var / 2)
                dists[nm] = LogNormal(mean=m, sd=m * math.sqrt(math.expm1(var)))
            else:
                dists[nm] = Normal(mean=mu, sd=math.sqrt(var))
        return Independent(dists)

    def with_moments(self, mean: np.ndarray, cov: np.ndarray) -> "Gaussian":
        return Gaussian(self.names, mean, cov, self.log)

    def as_spec(self) -> Dict[str, Any]:
        spec = {"kind": "gaussian", "names": list(self.names), "mean": self.mean.tolist(), "cov": self.cov.tolist(),
                "log": list(self.log)}
        if self.replicates:
            spec["replicates"] = [{"mean": m.tolist(), "cov": c.tolist()} for m, c in self.replicates]
        if self.provenance:
            spec["provenance"] = dict(self.provenance)
        return spec

    def describe(self) -> str:
        parts = []
        for j, nm in enumerate(self.names):
            mu, sd = self.mean[j], math.sqrt(self.cov[j, j])
            parts.append(f"{nm} ~ lognormal(median {math.exp(mu):.4g}, log-sd {sd:.3g})" if self.log[j]
                         else f"{nm} ~ normal({mu:.4g}, sd {sd:.3g})")
        return "gaussian population: " + ", ".join(parts)


@dataclass(frozen=True, eq=False)
class Empirical(Population):
    """The rows of a table, each drawn with probability 1 / rows (a bootstrap of them)."""

    names: Tuple[str, ...]
    rows: np.ndarray

    def __post_init__(self) -> None:
        names = _names(self.names, "names")
        rows = float_array("rows", self.rows, 2)
        if rows.ndim != 2 or rows.shape[1] != len(names) or rows.shape[0] < 1:
            raise InputError(f"an empirical population of {len(names)} fields needs rows (N, {len(names)}), "
                             f"got {rows.shape}")
        if not np.isfinite(rows).all():
            raise InputError("an empirical population's rows must be finite")
        object.__setattr__(self, "names", names)
        object.__setattr__(self, "rows", rows)

    @property
    def width(self) -> int:
        return 1

    def draw(self, u: np.ndarray) -> np.ndarray:
        idx = np.minimum((u[:, 0] * self.rows.shape[0]).astype(np.int64), self.rows.shape[0] - 1)
        return self.rows[idx]

    def as_spec(self) -> Dict[str, Any]:
        return {"kind": "empirical", "names": list(self.names), "rows": self.rows.tolist()}


@dataclass(frozen=True, eq=False)
class Mixture(Population):
    """Populations drawn with probabilities ``weights`` (normalised); the mixture varies
    the union of their fields, each component's missing ones at the nominal value."""

    components: Sequence[Population]
    weights: Sequence[float]
    base: Mapping[str, float] = field(default_factory=dict, compare=False)

    def __post_init__(self) -> None:
        comps = tuple(self.components)
        if len(comps) < 1 or not all(isinstance(c, Population) for c in comps):
            raise InputTypeError("`components` must be one or more Population objects")
        w = np.array([real(f"weights[{i}]", v) for i, v in enumerate(self.weights)])
        if w.size != len(comps) or (w < 0).any() or not w.sum() > 0:
            raise InputError(f"a mixture needs one weight >= 0 per component ({len(comps)}), not all 0")
        names: List[str] = []
        for c in comps:
            names += [n for n in c.names if n not in names]
        object.__setattr__(self, "components", comps)
        object.__setattr__(self, "weights", tuple((w / w.sum()).tolist()))
        object.__setattr__(self, "names", tuple(names))

    @property
    def width(self) -> int:
        return 1 + max(c.width for c in self.components)

    def resolve(self, base: Mapping[str, float]) -> "Mixture":
        return Mixture([c.resolve(base) for c in self.components], self.weights,
                       {n: float(base[n]) for n in self.names})

    def draw(self, u: np.ndarray) -> np.ndarray:
        missing = [n for n in self.names if n not in self.base and any(n not in c.names for c in self.components)]
        if missing:
            raise InputError(f"the mixture's components leave {missing} unset: resolve it against the nominal "
                             "shooter first (the analyses do)")
        pick = np.searchsorted(np.cumsum(self.weights)[:-1], u[:, 0], side="right")
        out = np.tile(np.array([self.base.get(n, np.nan) for n in self.names]), (u.shape[0], 1))
        for j, c in enumerate(self.components):
            rows = np.flatnonzero(pick == j)
            if rows.size:
                out[np.ix_(rows, np.array([self.names.index(n) for n in c.names]))] = c.draw(u[rows, 1:1 + c.width])
        return out

    def as_spec(self) -> Dict[str, Any]:
        return {"kind": "mixture", "weights": list(self.weights), "components": [c.as_spec() for c in self.components]}

    def describe(self) -> str:
        return "mixture: " + "; ".join(f"{100 * w:.3g} % {c.describe()}" for w, c in zip(self.weights, self.components))


def from_spec(spec: Mapping[str, Any]) -> Population:
    """A population from its :meth:`Population.as_spec` mapping."""
    if not isinstance(spec, Mapping) or "kind" not in spec:
        raise InputError("a population spec is a mapping with its `kind` (independent, gaussian, empirical, mixture)")
    kind = spec["kind"]
    try:
        if kind == "independent":
            return Independent(spec["dists"])
        if kind == "gaussian":
            reps = tuple((np.asarray(r["mean"], float), np.asarray(r["cov"], float))
                         for r in spec.get("replicates", ()))
            return Gaussian(tuple(spec["names"]), spec["mean"], spec["cov"], tuple(spec.get("log", ())), reps,
                            provenance=dict(spec.get("provenance") or {}))
        if kind == "empirical":
            return Empirical(tuple(spec["names"]), spec["rows"])
        if kind == "mixture":
            return Mixture([from_spec(c) for c in spec["components"]], spec["weights"])
    except KeyError as exc:
        raise InputError(f"a {kind} population spec lacks {exc.args[0]!r}") from None
    raise InputError(f"unknown population kind {kind!r}: independent, gaussian, empirical or mixture")


def load(path: Any) -> Population:
    """Read a population written by :meth:`Population.save`."""
    from ..util.validation import path as check_path

    p = check_path("path", path)
    try:
        with open(p, encoding="utf-8") as fh:
            data = json.load(fh)
    except OSError as exc:
        raise InputError(f"{p}: cannot read: {exc.strerror or exc}") from None
    except ValueError as exc:
        raise InputError(f"{p}: not a population file (JSON): {exc}") from None
    if not isinstance(data, Mapping) or data.get("format") != FORMAT:
        raise InputError(f"{p}: not a shoulderfire population file (no `format = {FORMAT!r}`)")
    return from_spec(data)


def record(path: Any) -> Dict[str, Any]:
    """A population file as a result records it: its content (the :meth:`Population.as_spec`
    mapping), the file it came from and the SHA-256 of that file's bytes, so that a replay
    draws from what the run drew from (:func:`from_record`)."""
    from ..util._io import sha256_of
    from ..util.validation import path as check_path

    p = check_path("path", path)
    return {**load(p).as_spec(), "source": str(p), "sha256": sha256_of(p)}


def from_record(spec: Mapping[str, Any]) -> Population:
    """The population a result recorded (:func:`record`, or a bare spec): drawn from the
    recorded content. A source file that still exists but has changed since is refused: the
    replay would not be what the file now says, and the file would not be what the run drew."""
    import os

    from ..util._io import sha256_of

    source, digest = spec.get("source"), spec.get("sha256")
    if isinstance(source, str) and isinstance(digest, str) and os.path.isfile(source):
        now = sha256_of(source)
        if now != digest:
            raise InputError(f"{source}: the population file has changed since the run that recorded it (SHA-256 "
                             f"{now[:12]}... against the recorded {digest[:12]}...): the replay draws from the "
                             "recorded content, which the file no longer holds; restore the file, or run again with "
                             "--population to draw from the new one", field="population")
    return from_spec({k: v for k, v in spec.items() if k not in ("source", "sha256")})


def as_population(dists: Any) -> Population:
    """A Population from itself or a mapping of field -> distribution (independent)."""
    if isinstance(dists, Population):
        return dists
    if isinstance(dists, Mapping):
        return Independent(dists)
    raise InputTypeError(f"a population is a Population or a mapping of field -> distribution, got "
                         f"{type(dists).__name__}")


__all__ = ["Population", "Independent", "Gaussian", "Empirical", "Mixture", "load", "from_spec", "as_population"]
