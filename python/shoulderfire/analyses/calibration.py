"""Fitting shooter (and shot) parameters to measured recoil, pitch and (spatial model) yaw.

The model is solved at the measured times (dense output, the steps are not
shortened); ``scipy.optimize.least_squares`` minimises the weighted residuals, its
Jacobian from forward differences solved in the same batch as the point itself.
"""
from __future__ import annotations

import math
import os
import warnings
from dataclasses import dataclass, field
from typing import Any, Dict, List, Mapping, Optional, Sequence, Tuple, Union

import numpy as np

from ..inputs.burst import Burst
from ..inputs.params import Params, model_params
from ..util import plausible
from ..util._repr import ShortRepr
from ..util.errors import InputError, InputTypeError, SolveError
from ..util.progress import bar as progress_bar
from ..util.tables import read_unit_csv
from ..util.validation import bounds as check_bounds
from ..util.validation import float_array, real
from ..util.validation import path as check_path
from .doe import UNITS, base_value, check_names, evaluate

#: Measured channels: state component, SI unit, and the rest value measured from (a Params
#: field). ``yaw`` needs the spatial model.
CHANNELS = {"recoil": ("x", "m", "X0"), "velocity": ("xdot", "m/s", None), "pitch": ("theta", "rad", "theta0"),
            "yaw": ("psi", "rad", "psi0")}
#: Units a CSV header may give, as factors to SI.
UNIT_FACTORS = {
    "t": {"s": 1.0, "ms": 1e-3},
    "recoil": {"m": 1.0, "mm": 1e-3},
    "velocity": {"m/s": 1.0, "mm/s": 1e-3},
    "pitch": {"rad": 1.0, "mrad": 1e-3, "deg": math.pi / 180.0},
    "yaw": {"rad": 1.0, "mrad": 1e-3, "deg": math.pi / 180.0},
}


#: scipy.optimize.least_squares' status codes in plain words.
_FIT_STATUS = {
    -1: "stopped: the fit was given improper input",
    0: "stopped: the evaluation limit was reached before the fit converged",
    1: "converged: the misfit's gradient is below its tolerance",
    2: "converged: the misfit changes less than its tolerance",
    3: "converged: the parameters change less than their tolerance",
    4: "converged: the misfit and the parameters both settled",
}


class CalibrationWarning(UserWarning):
    """Some fitted parameters are not identifiable from the data."""


def read_csv(path: str, units: Optional[Mapping[str, str]] = None) -> Dict[str, np.ndarray]:
    """Read measured series from a CSV file whose header names each column and its
    unit, e.g. ``t (ms), recoil (mm), velocity (m/s)``; returns SI arrays.

    Columns: ``t`` (s, ms), ``recoil`` = x - X0 (m, mm), ``velocity`` = x_dot (m/s,
    mm/s), ``pitch`` = theta - theta0 (rad, mrad, deg), ``yaw`` = psi - psi0 (rad,
    mrad, deg; positive muzzle to the left; spatial model). Every column states its
    unit, in the header or in ``units`` (``{"t": "ms", "recoil": "mm"}``): measured
    data in an unstated unit are refused, never taken as SI.
    """
    return read_unit_csv(path, UNIT_FACTORS, unit_required=True, given=units)


def _check_data(data: Union[str, "os.PathLike[str]", Mapping[str, Any]],
                units: Optional[Mapping[str, str]] = None) -> Dict[str, np.ndarray]:
    if units is not None and isinstance(data, Mapping):
        raise InputError("`units` is for a CSV file's columns; a mapping `data` is in SI units (s, m, m/s, rad)")
    if not isinstance(data, Mapping):
        if not isinstance(data, (str, os.PathLike)):
            raise InputTypeError(f"`data` must be a CSV path (str or pathlib.Path) or a mapping with 't' and "
                                 f"measured channels, got {type(data).__name__}")
        data = read_csv(check_path("data", data), units)
    if "t" not in data:
        raise InputError("`data` must be a CSV path or a mapping with 't' and measured channels")
    unknown = sorted(set(data) - {"t", *CHANNELS})
    if unknown:
        raise InputError(f"`data`: unknown channel(s) {unknown}; use {list(CHANNELS)}")
    t = float_array("data['t']", data["t"], 1)
    if t.ndim != 1 or t.size < 2 or not np.isfinite(t).all() or (np.diff(t) <= 0).any() or t[0] < 0:
        raise InputError("`data['t']` must be 1-D, finite, >= 0 and strictly increasing (s)")
    out = {"t": t}
    for ch in CHANNELS:
        if ch in data:
            v = float_array(f"data[{ch!r}]", data[ch], 1)
            if v.shape != t.shape or not np.isfinite(v).all():
                raise InputError(f"`data[{ch!r}]` must be finite with the shape of `t` {t.shape}")
            out[ch] = v
    if len(out) == 1:
        raise InputError(f"`data` holds no measured channel; give any of {list(CHANNELS)}")
    return out


@dataclass(frozen=True, repr=False)
class CalibrationResult(ShortRepr):
    """Fitted values with their uncertainty.

    Attributes
    ----------
    names : tuple of str
    values, stderr : dict name -> float
        Best fit and standard error (units of the field); ``inf`` where the data
        cannot identify the parameter.
    corr : ndarray (k, k)
        Correlation matrix of the estimates (NaN for unidentifiable ones).
    residual_rms : dict channel -> float
        RMS of (model - data) per channel (SI units).
    misfit : str
        Empty, or why the fit does not explain the data (a residual RMS above
        ``MISFIT_FRACTION``, a quarter, of the channel's RMS); :attr:`plausible` is then False.
    identifiable : bool
        False when the Jacobian is rank deficient (a CalibrationWarning was issued).
    params, burst : the fitted model.
    """

    names: Tuple[str, ...]
    values: Dict[str, float]
    stderr: Dict[str, float]
    corr: np.ndarray
    cov: np.ndarray
    residual_rms: Dict[str, float]
    identifiable: bool
    success: bool
    message: str
    nfev: int
    params: Params
    burst: Burst
    data: Dict[str, np.ndarray] = field(repr=False)
    fitted: Dict[str, np.ndarray] = field(repr=False)
    #: Why the fit does not explain the data ("" when it does; see MISFIT_FRACTION).
    misfit: str = ""

    @property
    def plausible(self) -> bool:
        """False when the residual is absurd (:attr:`misfit` says why)."""
        return not self.misfit

    def rows(self) -> List[Dict[str, Any]]:
        """One row per fitted parameter: value, standard error, unit (for CSV)."""
        return [{"parameter": n, "value": self.values[n], "stderr": self.stderr[n], "unit": UNITS[n]}
                for n in self.names]

    def _repr_items(self) -> list:
        return [("fit", ", ".join(f"{n} = {v:.4g} +- {self.stderr[n]:.2g} {UNITS[n]}" for n, v in self.values.items())),
                ("status", self.message), ("identifiable", str(self.identifiable)),
                ("residual RMS (SI)", ", ".join(f"{c} {v:.3g}" for c, v in self.residual_rms.items()))]

    def report(self, source: str = "the data") -> str:
        """The fitted values with their standard errors and units, and the residuals."""
        lines = [f"Calibration to {source}: {self.message} ({self.nfev} model evaluations)", "",
                 f"  {'param':<10}{'value':>14}{'std. error':>14}  unit"]
        lines += [f"  {r['parameter']:<10}{r['value']:>14.6g}{r['stderr']:>14.3g}  {r['unit']}" for r in self.rows()]
        lines.append("  residual RMS: " + ", ".join(f"{c} {v:.4g} {CHANNELS[c][1]}"
                                                  for c, v in self.residual_rms.items()))
        if not self.identifiable:
            lines.append("  warning: some parameters are not identifiable from these data (std. error inf)")
        if self.misfit:
            lines.append(f"  warning: {self.misfit}")
        loose = [n for n in self.names if math.isfinite(self.stderr[n]) and self.stderr[n] > abs(self.values[n])]
        if loose:
            lines.append(f"  note: {', '.join(loose)} poorly determined by these data (std. error above the value); "
                         "measure the channel they act on (pitch for K2, C2) or fix them")
        return "\n".join(lines)

    def to_dict(self) -> Dict[str, Any]:
        return {"values": self.values, "stderr": self.stderr, "corr": self.corr.tolist(),
                "residual_rms": self.residual_rms, "identifiable": self.identifiable,
                "success": self.success, "message": self.message, "nfev": self.nfev, "misfit": self.misfit,
                "units": {n: UNITS[n] for n in self.names}}

    def plot(self, axes: Any = None):
        """Measured (points) against fitted (line), one panel per channel."""
        from ..plots.plotting import plot_calibration

        return plot_calibration(self, axes=axes)


def _check_keys(what: str, given: Optional[Mapping[str, Any]], allowed: Sequence[str], kind: str) -> None:
    """Every key of ``given`` names one of ``allowed``: a bound or weight for something
    that is not fitted or measured would be ignored silently."""
    if given is None:
        return
    if not isinstance(given, Mapping):
        raise InputTypeError(f"`{what}` must be a mapping, got {type(given).__name__}")
    extra = [k for k in given if k not in allowed]
    if extra:
        from ..util.validation import did_you_mean

        raise InputError(f"`{what}` names {extra}, which are not among the {kind} {list(allowed)}"
                         f"{did_you_mean(str(extra[0]), allowed)}")


#: A fit whose residual RMS exceeds this fraction of a channel's RMS explains under 94 %
#: of it: not a fit of these data by this model (most often a unit slip).
MISFIT_FRACTION = 0.25


def _misfit(residual_rms: Mapping[str, float], d: Mapping[str, np.ndarray]) -> str:
    """"" for a fit that explains the data, else what is wrong in a sentence."""
    data_rms = {c: float(np.sqrt(np.mean(d[c] ** 2))) for c in residual_rms}
    bad = {c: r / data_rms[c] for c, r in residual_rms.items() if data_rms[c] > 0 and r > MISFIT_FRACTION * data_rms[c]}
    if not bad:
        return ""
    what = ", ".join(f"{c} {100 * f:.0f} %" for c, f in bad.items())
    return (f"the fit does not explain the data: the residual RMS is {what} of the channel's RMS (above "
            f"{100 * MISFIT_FRACTION:.0f} %). Check the units (t in ms read as s?), the burst (rounds, rate, "
            "impulse) and the model; these fitted values mean nothing")


def _split(names: Sequence[str], x: np.ndarray, params: Params, burst: Burst):
    p_kw = {n: float(v) for n, v in zip(names, x) if n in type(params).FIELDS}
    b_kw = {n: float(v) for n, v in zip(names, x) if n not in type(params).FIELDS}
    return params.replace(**p_kw), burst.replace(**b_kw)


def calibrate(data: Union[str, Mapping[str, Any]], fit: Sequence[str] = ("K1", "C1", "K2", "C2"),
              params: Optional[Params] = None, burst: Optional[Burst] = None,
              bounds: Optional[Mapping[str, Sequence[float]]] = None,
              weights: Optional[Mapping[str, float]] = None, *, x0: Optional[Mapping[str, float]] = None,
              rel_step: float = 1e-5, threads: Optional[int] = None, model: Optional[str] = None,
              progress: bool = True, units: Optional[Mapping[str, str]] = None,
              **solve_kw: Any) -> CalibrationResult:
    """Fit parameters to measured recoil displacement, velocity, pitch and/or yaw.

    Parameters
    ----------
    data : str or mapping
        A CSV path (read with pandas' ``read_csv``) or ``{"t": s, "recoil": m, "velocity": m/s,
        "pitch": rad, "yaw": rad}`` with any subset of the channels; recoil = x - X0,
        pitch = theta - theta0, yaw = psi - psi0 (positive muzzle to the left; the
        spatial model, chosen by itself when the data have yaw).
    fit : sequence of str
        Fields to fit: fields of the model's parameters (the yaw fields e, IT, K3, C3
        with the spatial model) and/or ``impulse``, ``duration`` (the shot force is
        rarely known), ``rate_rpm``, ``barrel_time``.
    model : {"planar", "spatial"}, optional
        The model; by default that of ``params``, or spatial when ``data`` has yaw.
    progress : bool
        A progress bar of the Jacobian evaluations on stderr when it is a terminal.
    units : mapping column -> unit, optional
        For a CSV ``data``: the units of the columns whose header gives none, e.g.
        ``{"t": "ms", "recoil": "mm"}``. A column with no unit anywhere is an error.
    params, burst : optional
        The model for every field not fitted, and the starting point.
    bounds : mapping name -> (low, high), optional
        Default: base / 100 .. base x 100 (fields whose base is 0 need bounds).
    weights : mapping channel -> float, optional
        Weight of each channel's residuals (1 / its noise sd). Default 1 / RMS of the
        channel's data, which makes channels in different units comparable.
    x0 : mapping, optional
        Starting values (default: the base values).
    rel_step : float
        Relative forward-difference step of the Jacobian.
    **solve_kw
        t_end (default: the last measured time), rtol (default 1e-8), atol, gravity.

    Returns
    -------
    CalibrationResult
        Standard errors from s^2 (J^T J)^-1 with s^2 = weighted RSS / (m - k).

    Warns
    -----
    CalibrationWarning
        When the data cannot identify some parameters (rank-deficient Jacobian);
        their standard errors are ``inf``.
    """
    from scipy.optimize import least_squares

    d = _check_data(data, units)
    params = _model_for(d, params, model)
    fit_problem = _Problem.of(d, fit, params, Burst() if burst is None else burst, bounds, weights, x0, rel_step,
                              threads, solve_kw)
    names, channels, scale = fit_problem.names, fit_problem.channels, fit_problem.scale
    with progress_bar(progress, None, "fit", unit="step") as bar:
        def counted(z: np.ndarray):
            bar.update(1)
            return fit_problem.residuals_and_jacobian(z)

        sol = least_squares(lambda z: counted(z)[0], fit_problem.start / scale,
                            jac=lambda z: fit_problem.residuals_and_jacobian(z)[1],
                            bounds=(fit_problem.lo / scale, fit_problem.hi / scale), x_scale="jac", method="trf")
    x_fit = sol.x * scale
    r, jz = fit_problem.residuals_and_jacobian(sol.x)
    cov, se, corr, unident, rank = _covariance(r, jz / scale)  # the Jacobian in physical units
    identifiable = not unident.any()
    if not identifiable:
        warnings.warn(f"the data cannot identify {[n for n, u_ in zip(names, unident) if u_]} "
                      f"(Jacobian rank {rank} of {len(names)}); their standard errors are inf",
                      CalibrationWarning, stacklevel=2)
    fitted_model = fit_problem.model_rows(x_fit[None, :])[0]
    p_fit, b_fit = _split(names, x_fit, params, fit_problem.burst)
    residual_rms = {c: float(np.sqrt(np.mean((fitted_model[j] - d[c]) ** 2))) for j, c in enumerate(channels)}
    misfit = _misfit(residual_rms, d)
    if misfit:
        warnings.warn(misfit, CalibrationWarning, stacklevel=2)
    return CalibrationResult(
        names=names, values=dict(zip(names, x_fit.tolist())), stderr=dict(zip(names, se.tolist())),
        corr=corr, cov=cov,
        residual_rms=residual_rms, misfit=misfit,
        identifiable=identifiable, success=bool(sol.success),
        message=_FIT_STATUS.get(int(sol.status), str(sol.message)), nfev=int(sol.nfev),
        params=p_fit, burst=b_fit, data=d, fitted={c: fitted_model[j] for j, c in enumerate(channels)})


def _model_for(d: Mapping[str, np.ndarray], params: Optional[Params], model: Optional[str]) -> Params:
    """The fit's parameters: ``params`` in ``model``, the spatial model when the data
    have yaw and nothing else is asked for; a yaw channel refused by the planar model."""
    if "yaw" in d and model is None and (params is None or params.MODEL == "planar"):
        model = "spatial"
    params = model_params(params, model)
    if "yaw" in d and params.MODEL != "spatial":
        raise InputError("a measured yaw channel needs the spatial model (model='spatial')")
    return params


@dataclass
class _Problem:
    """One fit, checked and set up: the fitted fields with their base values, start,
    bounds and scale; the measured channels with their weights; the model and solver
    options; and the weighted residuals with their forward-difference Jacobian (one batch
    per evaluation, the last kept for the solver's jac call at the same point)."""

    data: Dict[str, np.ndarray]
    names: Tuple[str, ...]
    channels: List[str]
    params: Params
    burst: Burst
    start: np.ndarray
    lo: np.ndarray
    hi: np.ndarray
    scale: np.ndarray
    weights: Dict[str, float]
    rel_step: float
    threads: Optional[int]
    solve_kw: Dict[str, Any]
    cache: Dict[bytes, Tuple[np.ndarray, np.ndarray]] = field(default_factory=dict)

    @classmethod
    def of(cls, d: Dict[str, np.ndarray], fit: Sequence[str], params: Params, burst: Burst,
           bounds: Optional[Mapping[str, Sequence[float]]], weights: Optional[Mapping[str, float]],
           x0: Optional[Mapping[str, float]], rel_step: float, threads: Optional[int],
           solve_kw: Mapping[str, Any]) -> "_Problem":
        names = check_names(fit, "fit", params=params)
        channels = [c for c in CHANNELS if c in d]
        rel_step = real("rel_step", rel_step, positive=True)
        if rel_step > 0.1:
            raise InputError(f"`rel_step` is a relative difference step, > 0 and <= 0.1, got {rel_step:.6g}")
        _check_keys("bounds", bounds, names, "fitted fields")
        _check_keys("weights", weights, channels, "measured channels")
        t = d["t"]
        kw = {"rtol": 1e-8, "atol": 1e-11, **solve_kw}
        kw.setdefault("t_end", float(t[-1]))
        plausible.check({"t_end": kw["t_end"]}, "the fit's end time (the last measured time, unless given)")
        if t[-1] > kw["t_end"]:
            raise InputError(f"measured times reach {t[-1]} s, beyond t_end = {kw['t_end']} s")
        base = np.array([base_value(n, params, burst) for n in names])
        start = base.copy()
        for n, v in (x0 or {}).items():
            if n not in names:
                raise InputError(f"`x0` names {n!r}, which is not fitted")
            start[names.index(n)] = real(f"x0[{n!r}]", v)
        lo, hi = _fit_bounds(names, base, start, bounds)
        w = {}
        for c in channels:
            if weights and c in weights:
                w[c] = real(f"weights[{c!r}]", weights[c], positive=True)
            else:
                rms = float(np.sqrt(np.mean(d[c] ** 2)))
                w[c] = 1.0 / rms if rms > 0 else 1.0
        return cls(d, names, channels, params, burst, start, lo, hi, np.where(base != 0, np.abs(base), hi - lo), w,
                   rel_step, threads, kw)

    def model_rows(self, xs: np.ndarray) -> np.ndarray:
        """Model channels at the measured times for each row of xs: (rows, channels, m)."""
        t, names, params = self.data["t"], self.names, self.params
        batch = evaluate({n: xs[:, i] for i, n in enumerate(names)}, params, self.burst, threads=self.threads,
                         t_eval=t, **self.solve_kw)
        if not batch.success.all():
            bad = int(np.flatnonzero(~batch.success)[0])
            raise SolveError(f"a solve failed during the fit at {dict(zip(names, xs[bad].tolist()))}: "
                             f"{batch.messages[bad]}")
        out = np.empty((xs.shape[0], len(self.channels), t.size))
        for j, c in enumerate(self.channels):
            state, _, rest = CHANNELS[c]
            col = type(params).STATE.index(state)
            # Recoil and pitch are measured from the rest value, which may itself be fitted.
            ref = 0.0 if rest is None else (xs[:, names.index(rest)][:, None] if rest in names
                                            else getattr(params, rest))
            assert batch.samples is not None  # t_eval was given
            out[:, j, :] = batch.samples[:, col, :] - ref
        return out

    def weighted(self, models: np.ndarray) -> np.ndarray:
        return np.concatenate([self.weights[c] * (models[..., j, :] - self.data[c])
                               for j, c in enumerate(self.channels)], axis=-1)

    def residuals_and_jacobian(self, z: np.ndarray) -> Tuple[np.ndarray, np.ndarray]:
        """The weighted residuals at the scaled point z and their Jacobian in z."""
        key = z.tobytes()
        if key not in self.cache:
            scale, hi = self.scale, self.hi
            x = z * scale
            steps = self.rel_step * np.maximum(np.abs(x), scale * 1e-3)
            # Step inward near an upper bound so every perturbed point stays feasible.
            steps = np.where(x + steps > hi, -steps, steps)
            xs = np.vstack([x, x + np.diag(steps)])
            r = self.weighted(self.model_rows(xs))
            jac = ((r[1:] - r[0]) / (steps / scale)[:, None]).T
            self.cache.clear()
            self.cache[key] = (r[0], jac)
        return self.cache[key]


def _fit_bounds(names: Sequence[str], base: np.ndarray, start: np.ndarray,
                bounds: Optional[Mapping[str, Sequence[float]]]) -> Tuple[np.ndarray, np.ndarray]:
    """Each fitted field's (low, high): the given bounds, else base / 100 .. base x 100."""
    lo, hi = np.empty(len(names)), np.empty(len(names))
    for i, n in enumerate(names):
        if bounds and n in bounds:
            lo[i], hi[i] = check_bounds(f"bounds[{n!r}]", bounds[n])
        elif base[i] > 0:
            lo[i], hi[i] = base[i] / 100.0, base[i] * 100.0
        else:
            raise InputError(f"`{n}` has base value {base[i]}: give `bounds={{{n!r}: (low, high)}}`")
        if not (lo[i] < hi[i] and lo[i] <= start[i] <= hi[i]):
            raise InputError(f"`{n}`: need low < high and the start {start[i]} inside [{lo[i]}, {hi[i]}]")
    return lo, hi


def _covariance(r: np.ndarray, jac: np.ndarray) -> Tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, int]:
    """(cov, standard errors, correlations, unidentifiable flags, rank) from the residuals
    ``r`` and the Jacobian ``jac`` (m, k): s^2 (J^T J)^-1 on the identifiable subspace of the
    SVD, s^2 = RSS / (m - k); a parameter that loads on a null direction gets an infinite
    standard error and NaN correlations."""
    m, k = jac.shape
    dof = max(m - k, 1)
    s2 = float(r @ r) / dof
    u, sv, vt = np.linalg.svd(jac, full_matrices=False)
    tol = sv.max() * max(m, k) * 1e-10 if sv.size else 0.0
    good = sv > tol
    cov = s2 * (vt[good].T / sv[good] ** 2) @ vt[good]
    null_load = (vt[~good] ** 2).sum(axis=0) if (~good).any() else np.zeros(k)
    unident = null_load > 1e-6
    se = np.sqrt(np.maximum(np.diag(cov), 0.0))
    se[unident] = np.inf
    with np.errstate(invalid="ignore", divide="ignore"):
        corr = cov / np.outer(se, se)
    corr[unident, :] = np.nan
    corr[:, unident] = np.nan
    return cov, se, corr, unident, int(good.sum())
