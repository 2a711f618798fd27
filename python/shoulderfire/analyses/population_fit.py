"""From fitted shooters to their population: a two-stage random-effects estimate.

Stage one fits each shooter (:func:`~shoulderfire.calibrate`), giving estimates
theta_i with covariances S_i. Stage two takes the population's mean as the estimates'
mean and its covariance as the estimates' sample covariance less the mean of the S_i:
the spread of the estimates is the shooters' own spread plus each fit's noise, and only
the first belongs to the population (the "two-stage" method of nonlinear mixed-effects
practice: Steimer et al. 1984; Davidian and Giltinan 1995, ch. 5). Positive fields are
taken in log space (their S_i by the delta method), so the population is a
multivariate lognormal there. A difference of covariances need not be positive
semi-definite: its negative eigenvalues, directions in which the fits' noise explains
all the spread, are set to 0 and reported.

The population's own uncertainty, from its finite number of shooters, is a bootstrap
over the shooters (each replicate redoes stage two on shooters drawn with replacement), or
with ``method="bayes"`` a posterior: the hierarchical normal model z_i ~ N(mu, Sigma + S_i)
(the fits' estimates in log space about the population's mean, their spread the
population's plus each fit's own) sampled by emcee (the ``bayes`` extra) under
:data:`PRIOR`: flat on mu, LKJ on the correlations and half-Student-t on the sds, a prior on
Sigma itself and so the same whatever the order of the fields; its estimate is then the
posterior's mean of mu and of Sigma. docs/calibration.md's coverage study measures how
often each method's 90 % intervals hold the truth.
"""
from __future__ import annotations

import warnings
from typing import Any, Dict, List, Mapping, Optional, Sequence, Tuple

import numpy as np

from ..inputs.population import Gaussian
from ..util import plausible
from ..util.errors import InputError, InputTypeError
from ..util.validation import float_array, integer


class PopulationWarning(UserWarning):
    """The fits cannot resolve part of the population's spread."""


def _moments(est: np.ndarray, covs: np.ndarray) -> Tuple[np.ndarray, np.ndarray, float]:
    """(mean, between-shooter covariance projected to PSD, the largest eigenvalue set to 0)."""
    mean = est.mean(axis=0)
    between = np.cov(est, rowvar=False, ddof=1).reshape(est.shape[1], est.shape[1]) - covs.mean(axis=0)
    between = 0.5 * (between + between.T)
    w, v = np.linalg.eigh(between)
    clipped = float(-w.min()) if w.min() < 0 else 0.0
    return mean, (v * np.clip(w, 0.0, None)) @ v.T, clipped


def population_from_estimates(names: Sequence[str], estimates: Any, covs: Any, *, log: Optional[Sequence[bool]] = None,
                              bootstrap: int = 200, seed: Any = 0, method: str = "bootstrap",
                              provenance: Optional[Mapping[str, Any]] = None) -> Gaussian:
    """The two-stage population of shooters whose fitted ``estimates`` (m, k) have
    covariances ``covs`` (m, k, k), both in the fields' units. ``log`` marks the fields
    taken in log space (default: those whose estimates are all > 0 and whose plausible
    range is positive). Its uncertainty: ``bootstrap`` replicates (0: none), over the
    shooters with ``method="bootstrap"``, or as many posterior draws of (mean, cov) with
    ``method="bayes"`` (emcee). The population records how it was made (``provenance``:
    the method, the replicates, the seed, the prior, and what the caller adds)."""
    names = tuple(names)
    est = float_array("estimates", estimates, 2)
    cov = float_array("covs", covs, 3)
    m, k = est.shape if est.ndim == 2 else (0, 0)
    if k != len(names) or cov.shape != (m, k, k):
        raise InputError(f"estimates must be (shooters, {len(names)}) and covs (shooters, {len(names)}, "
                         f"{len(names)}), got {est.shape} and {cov.shape}")
    if m < 2:
        raise InputError(f"a population needs two or more fitted shooters, got {m}")
    if not (np.isfinite(est).all() and np.isfinite(cov).all()):
        raise InputError("every fitted value and its covariance must be finite (an unidentifiable fit has inf "
                         "standard errors: fix that field, or leave it out of `names`)")
    if log is None:
        log = [bool((est[:, j] > 0).all() and plausible.PLAUSIBLE.get(n, plausible.PLAUSIBLE["K1"]).low >= 0)
               for j, n in enumerate(names)]
    log = tuple(bool(v) for v in log)
    if len(log) != k:
        raise InputError(f"`log` gives {len(log)} flags for {k} fields")
    for j, n in enumerate(names):
        if log[j] and not (est[:, j] > 0).all():
            raise InputError(f"{n} is taken in log space but an estimate is <= 0; give log=False for it")
    jac = np.where(log, 1.0 / np.where(log, est, 1.0), 1.0)  # d(log x)/dx = 1 / x
    z = np.where(log, np.log(np.where(log, est, 1.0)), est)
    zc = cov * jac[:, :, None] * jac[:, None, :]
    mean, between, clipped = _moments(z, zc)
    if clipped > 1e-12 * max(float(np.abs(between).max()), 1e-300):
        warnings.warn(f"the fits' own noise explains all the spread of the {m} shooters in some direction (an "
                      f"eigenvalue of {-clipped:.3g} set to 0): the population is narrower than its estimates there; "
                      "more or better-measured shooters resolve it", PopulationWarning, stacklevel=2)
    if m <= k:
        warnings.warn(f"{m} shooters for {k} fields: the covariance has rank at most {m - 1}; fit more shooters or "
                      "fewer fields", PopulationWarning, stacklevel=2)
    count = integer("bootstrap", bootstrap, low=0)
    if method == "bayes":
        reps = _posterior(z, zc, mean, between, count, seed)
        # The estimate is the posterior's: its mean of mu and of Sigma.
        mean, between = np.mean([r[0] for r in reps], axis=0), np.mean([r[1] for r in reps], axis=0)
    elif method == "bootstrap":
        reps = []
        rng = np.random.default_rng(seed)
        for _ in range(count):
            pick = rng.integers(0, m, m)
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", RuntimeWarning)
                mu, cv, _ = _moments(z[pick], zc[pick])
            reps.append((mu, cv))
    else:
        raise InputError(f"`method` must be 'bootstrap' or 'bayes', got {method!r}")
    made = {"method": method, "replicates": count, "seed": seed if isinstance(seed, int) else None,
            "shooters": m, **({"prior": PRIOR} if method == "bayes" else {}), **(provenance or {})}
    return Gaussian(names, mean, between, log, tuple(reps), provenance=made)


#: The Bayesian population's prior (``method="bayes"``), in words, as the population records
#: it. It is a prior on Sigma itself, so it does not depend on the order of the fields.
PRIOR = ("flat on the mean (log space); Sigma = D R D with R ~ LKJ(eta=1) (uniform over correlation matrices) and "
         "each sd ~ half-Student-t(3, scale 2.5 x the spread of that field's estimates), independently")
#: The prior's LKJ shape and half-Student-t degrees of freedom and scale factor.
LKJ_ETA, SD_DOF, SD_SCALE = 1.0, 3.0, 2.5
#: The sampler's burn-in steps and the thinning of what follows.
CHAIN = (500, 10)


def _cholesky_of(theta: np.ndarray, k: int) -> np.ndarray:
    """The lower-triangular factor whose diagonal is exp of the first k entries."""
    low = np.zeros((k, k))
    low[np.diag_indices(k)] = np.exp(theta[:k])
    low[np.tril_indices(k, -1)] = theta[k:]
    return low


def log_prior_sigma(sigma: np.ndarray, scale: np.ndarray) -> np.ndarray:
    """The log prior density on Sigma itself (up to a constant) of covariances ``sigma``
    (w, k, k) whose sds' half-Student-t scales are ``scale`` (k,): the sds' half-Student-t
    and R's LKJ, less k sum log sd (the Jacobian of Sigma -> (sd, R), Sigma = D R D).
    Permuting the fields (with their scales) leaves it unchanged."""
    k = sigma.shape[-1]
    sd = np.sqrt(np.diagonal(sigma, axis1=1, axis2=2))
    log_det_r = np.linalg.slogdet(sigma)[1] - 2.0 * np.log(sd).sum(axis=1)
    half_t = -0.5 * (SD_DOF + 1.0) * np.log1p((sd / scale) ** 2 / SD_DOF)
    return half_t.sum(axis=1) + (LKJ_ETA - 1.0) * log_det_r - k * np.log(sd).sum(axis=1)


def log_jacobian_of_factor(low: np.ndarray) -> np.ndarray:
    """log |d Sigma / d theta| of the sampler's coordinates theta = (log L_jj, L_ij below the
    diagonal) for factors ``low`` (w, k, k), Sigma = L L^T: the Cholesky map's
    2^k prod_j L_jj^(k - j + 1) (j from 1), times prod_j L_jj for the log diagonal (less the
    constant k log 2)."""
    k = low.shape[-1]
    return (np.arange(k + 1, 1, -1) * np.log(np.diagonal(low, axis1=1, axis2=2))).sum(axis=1)


def _posterior(z: np.ndarray, zc: np.ndarray, mean: np.ndarray, between: np.ndarray, draws: int,
               seed: Any) -> list:
    """``draws`` posterior samples of (mu, Sigma) of the hierarchical normal model under
    :data:`PRIOR`, by emcee."""
    from ..util.extras import install_hint

    try:
        import emcee
    except ImportError:
        raise ImportError(f"a Bayesian population needs emcee: {install_hint('bayes')}") from None
    m, k = z.shape
    if draws < 1:
        raise InputError("`bootstrap` (the posterior draws with method='bayes') must be >= 1")

    tril = np.tril_indices(k, -1)
    scale = SD_SCALE * np.maximum(z.std(axis=0, ddof=1), 1e-12)

    def log_post(ps: np.ndarray) -> np.ndarray:
        """The log posterior of each walker's (mu, log diag L, L's lower entries): all
        walkers and shooters at once (batched Cholesky)."""
        out = np.full(ps.shape[0], -np.inf)
        ok = np.isfinite(ps).all(axis=1) & (ps[:, k:2 * k] < 20).all(axis=1)
        p = ps[ok]
        low = np.zeros((p.shape[0], k, k))
        low[:, np.arange(k), np.arange(k)] = np.exp(p[:, k:2 * k])
        low[:, tril[0], tril[1]] = p[:, 2 * k:]
        c = (low @ np.swapaxes(low, 1, 2))[:, None] + zc[None]  # (walkers, m, k, k)
        chol = np.linalg.cholesky(c)
        r = np.linalg.solve(chol, (z[None] - p[:, None, :k])[..., None])[..., 0]
        logdet = np.log(np.diagonal(chol, axis1=2, axis2=3)).sum(axis=(1, 2))
        sigma = low @ np.swapaxes(low, 1, 2)
        prior = log_prior_sigma(sigma, scale) + log_jacobian_of_factor(low)
        out[ok] = -0.5 * (r ** 2).sum(axis=(1, 2)) - logdet + prior
        return out

    # Start about the two-stage estimate (its zero directions at a small spread).
    w, v = np.linalg.eigh(between)
    floor = 1e-2 * max(float(np.diag(zc.mean(axis=0)).max()), float(np.diag(between).max()), 1e-12)
    start_low = np.linalg.cholesky((v * np.maximum(w, floor)) @ v.T)
    p0 = np.concatenate([mean, np.log(np.diag(start_low)), start_low[np.tril_indices(k, -1)]])
    ndim = p0.size
    walkers = max(4 * ndim, 32)
    rng = np.random.default_rng(seed)
    start = p0 + 1e-3 * rng.standard_normal((walkers, ndim))
    sampler = emcee.EnsembleSampler(walkers, ndim, log_post, vectorize=True)
    sampler.random_state = np.random.RandomState(int(rng.integers(2 ** 31))).get_state()  # reproducible
    burn, thin = CHAIN
    steps = burn + thin * max(1, -(-draws // walkers))
    sampler.run_mcmc(start, steps, progress=False)
    chain = sampler.get_chain(discard=burn, thin=thin, flat=True)[:draws]
    out = []
    for p in chain:
        low = _cholesky_of(p[k:], k)
        out.append((p[:k].copy(), low @ low.T))
    return out


def stack_estimates(fits: Sequence[Tuple[str, Mapping[str, Any]]], names: Optional[Sequence[str]] = None,
                    accept_flagged: Sequence[str] = ()
                    ) -> Tuple[Tuple[str, ...], np.ndarray, np.ndarray, Dict[str, List[str]]]:
    """(names, estimates (m, k), covariances (m, k, k), the flagged fits admitted) of fits
    given as (label, record): a fit's record (``CalibrationResult.to_dict()`` or its
    ``calibrate --json`` file) holds its fitted ``values`` in order and their ``cov``. Only
    fits that passed their own checks, of one model and fields, unless ``accept_flagged``
    names them (:func:`~shoulderfire.analyses.population_admission.admit`). ``names``
    default to the fields every fit fitted, the trigger offsets left out. The one reading
    of fits, from results or from their files."""
    from .fit_problem import is_offset
    from .population_admission import admit

    if len(fits) < 2:
        raise InputError(f"a population needs two or more fitted shooters, got {len(fits)}")
    orders = [list(rec["values"]) for _, rec in fits]
    if names is None:
        names = [n for n in orders[0] if not is_offset(n) and all(n in order for order in orders)]
        if not names:
            fitted = "; ".join(f"{label}: {', '.join(n for n in order if not is_offset(n)) or 'none'}"
                               for (label, _), order in zip(fits, orders))
            raise InputError(f"the fits have no field in common, so there is no population of them ({fitted}); "
                             "fit the same fields for every shooter")
    names = tuple(names)
    est, covs = [], []
    for (label, rec), order in zip(fits, orders):
        values, cov = rec["values"], np.asarray(rec["cov"], dtype=np.float64)
        missing = [n for n in names if n not in order]
        if missing:
            raise InputError(f"{label} did not fit {missing}")
        c = _checked_cov(label, list(order), cov)
        idx = [list(order).index(n) for n in names]
        row = [_checked_value(label, n, values[n]) for n in names]
        est.append(row)
        covs.append(c[np.ix_(idx, idx)])
    # After each file's own consistency: a fit that cannot be read is an error before a flag.
    admitted = admit([(label, order, rec) for (label, rec), order in zip(fits, orders)], accept_flagged)
    return names, np.array(est, dtype=np.float64).reshape(len(fits), len(names)), \
        np.array(covs, dtype=np.float64).reshape(len(fits), len(names), len(names)), admitted


def _checked_cov(label: str, order: Sequence[str], cov: Any) -> np.ndarray:
    """A fit's covariance, checked against its fitted names: square of their count (else its
    rows would be read against the wrong fields), finite, symmetric and positive
    semi-definite (to rounding)."""
    c = np.asarray(cov, dtype=np.float64)
    k = len(order)
    if c.shape != (k, k):
        raise InputError(f"{label}: its covariance is {c.shape[0] if c.ndim else 0}x"
                         f"{c.shape[1] if c.ndim > 1 else 0} but it fitted {k} values ({', '.join(order)}): the "
                         "file is inconsistent, so its rows cannot be matched to its fields")
    if not np.isfinite(c).all():
        raise InputError(f"{label}: its covariance is not finite (an unidentifiable fit has inf standard errors: "
                         "fix that field in the fit, or leave it out with --names)")
    scale = max(float(np.abs(c).max()), 1e-300)
    if not np.allclose(c, c.T, rtol=1e-8, atol=1e-12 * scale):
        raise InputError(f"{label}: its covariance is not symmetric (largest asymmetry "
                         f"{float(np.abs(c - c.T).max()):.3g}): not a fit's covariance")
    d = np.sqrt(np.clip(np.diag(c), 1e-300, None))
    if np.linalg.eigvalsh(c / np.outer(d, d)).min() < -1e-8:
        raise InputError(f"{label}: its covariance is not positive semi-definite: not a fit's covariance")
    return c


def _checked_value(label: str, name: str, value: Any) -> float:
    """A fitted value, finite and inside its field's domain (the inputs' own validators)."""
    import math

    from ..inputs.burst import Burst
    from ..inputs.mechanism import GROUP_FIELDS, OperatingGroup
    from ..inputs.params import SpatialParams

    if not isinstance(value, (int, float)) or isinstance(value, bool) or not math.isfinite(value):
        raise InputError(f"{label}: its fitted {name} is {value!r}, not a finite number")
    v = float(value)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", plausible.ParameterWarning)  # only the domain here
        try:
            one: Dict[str, Any] = {name: v}
            if name in SpatialParams.FIELDS:
                SpatialParams().replace(**one)
            elif name in GROUP_FIELDS:
                OperatingGroup(**one)
            elif hasattr(Burst, name):
                Burst(**one)
        except InputError as exc:
            raise InputError(f"{label}: its fitted {name} = {v:g} is outside the field's domain ({exc})") from None
    return v


def population_from_fits(fits: Sequence[Any], names: Optional[Sequence[str]] = None, *,
                         log: Optional[Sequence[bool]] = None, bootstrap: int = 200, seed: Any = 0,
                         method: str = "bootstrap", accept_flagged: Sequence[int] = ()) -> Gaussian:
    """The population of the shooters fitted by ``fits``
    (:class:`~shoulderfire.analyses.calibration.CalibrationResult`, one per shooter):
    a :class:`~shoulderfire.inputs.population.Gaussian` of ``names`` (default: the fields
    every fit fitted, the offsets left out) by the two-stage estimate, with ``bootstrap``
    replicates of its own uncertainty (0 for none): over the shooters, or with
    ``method="bayes"`` posterior draws of the hierarchical model (emcee).

    Only fits that passed their own checks enter (converged, describing their data, off
    the search's bounds, identifiable), all of one model and one set of fields: any other
    is refused by name (an :class:`~shoulderfire.InputError`), unless its index is in
    ``accept_flagged``; the population records each one admitted so, and why
    (``provenance["admitted_flagged"]``)."""
    fits = list(fits)
    for i, f in enumerate(fits):
        if not hasattr(f, "cov") or not hasattr(f, "offsets"):
            raise InputTypeError(f"`fits[{i}]` is a {type(f).__name__}, not a CalibrationResult")
    accept = [f"`fits[{integer('accept_flagged', i, low=0)}]`" for i in accept_flagged]
    names, est, covs, admitted = stack_estimates([(f"`fits[{i}]`", f.to_dict()) for i, f in enumerate(fits)], names,
                                                 accept)
    return population_from_estimates(names, est, covs, log=log, bootstrap=bootstrap, seed=seed, method=method,
                                     provenance={"admitted_flagged": admitted})
