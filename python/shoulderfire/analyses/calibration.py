"""Fitting shooter (and shot) parameters to measured recoil, pitch and (spatial model) yaw.

The model is solved at the measured times (dense output, the steps are not
shortened); ``scipy.optimize.least_squares`` minimises the weighted residuals, its
Jacobian from forward differences solved in the same batch as the point itself, and the
trigger offset's column from the model's own rates. The problem's set-up is
:mod:`~shoulderfire.analyses.fit_problem`, the goodness-of-fit tests and the model
comparison :mod:`~shoulderfire.analyses.fit_quality`.
"""
from __future__ import annotations

import math
import os
import warnings
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Dict, List, Mapping, Optional, Sequence, Tuple, Union

import numpy as np

from ..inputs.burst import Burst
from ..inputs.params import Params, model_params
from ..util._repr import ShortRepr
from ..util.errors import InputError, InputTypeError
from ..util.progress import bar as progress_bar
from ..util.tables import read_unit_csv
from ..util.validation import float_array, real
from ..util.validation import path as check_path
from .doe import UNITS
from .fit_problem import CHANNELS, Problem, Trial, is_offset
from .fit_quality import Quality, at_bounds, compare_models, correlated_pairs, quality

if TYPE_CHECKING:  # pragma: no cover
    from .prediction import Band

__all__ = ["CHANNELS", "UNIT_FACTORS", "CalibrationResult", "CalibrationWarning", "calibrate", "compare_models",
           "noise_si", "passive_of", "read_csv"]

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

#: A fit whose residual RMS exceeds this fraction of a channel's RMS explains under 94 %
#: of it: not a fit of these data by this model (most often a unit slip).
MISFIT_FRACTION = 0.25


class CalibrationWarning(UserWarning):
    """A fit not to trust as it stands: parameters the data cannot identify, an estimate
    on a bound of the search, or a model that does not describe the data."""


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


def noise_si(noise: Mapping[str, Any]) -> Dict[str, float]:
    """Each channel's noise sd in SI from a number (SI) or a string with a unit of the
    channel's column, e.g. ``{"recoil": "0.2 mm", "pitch": "0.1mrad"}``."""
    import re

    out = {}
    for ch, v in noise.items():
        if ch not in CHANNELS:
            raise InputError(f"noise: unknown channel {ch!r}; the channels are {list(CHANNELS)}")
        if isinstance(v, str):
            m = re.fullmatch(r"\s*([-+0-9.eE]+)\s*([A-Za-z/]*)\s*", v)
            factors = UNIT_FACTORS[ch]
            if not m or (m.group(2) and m.group(2) not in factors):
                raise InputError(f"noise[{ch!r}] = {v!r}: expected a number with one of the units {list(factors)}, "
                                 "e.g. '0.2 mm' (a bare number is SI)")
            try:
                value = float(m.group(1))
            except ValueError:
                raise InputError(f"noise[{ch!r}] = {v!r}: {m.group(1)!r} is not a number") from None
            v = value * (factors[m.group(2)] if m.group(2) else 1.0)
        out[ch] = real(f"noise[{ch!r}]", v, positive=True)
    return out


def passive_of(fit: Sequence[str], params: Params) -> Tuple[Tuple[str, ...], Params]:
    """The passive model nested in a controlled one: the fitted fields without the aim
    control's, and the shooter with its gains at 0 (no torque: the delay and the limit
    then do nothing)."""
    from ..inputs.control import FIELDS as CONTROL_FIELDS

    off = {"Kp_theta": 0.0, "Kd_theta": 0.0}
    if params.MODEL == "spatial":
        off.update(Kp_psi=0.0, Kd_psi=0.0)
    return tuple(n for n in fit if n not in CONTROL_FIELDS), params.replace(**off)


def _check_data(data: Union[str, "os.PathLike[str]", Mapping[str, Any]],
                units: Optional[Mapping[str, str]] = None, what: str = "data") -> Dict[str, np.ndarray]:
    """One trial's measured series, checked (SI): ``t`` strictly increasing, negative
    times (samples before the trigger) allowed; a non-finite value is refused with its
    row."""
    if units is not None and isinstance(data, Mapping):
        raise InputError("`units` is for a CSV file's columns; a mapping `data` is in SI units (s, m, m/s, rad)")
    row0, where = 0, f"`{what}`"
    if not isinstance(data, Mapping):
        if not isinstance(data, (str, os.PathLike)):
            raise InputTypeError(f"`{what}` must be a CSV path (str or pathlib.Path), a mapping with 't' and "
                                 f"measured channels, or a list of them (trials), got {type(data).__name__}")
        where = os.fspath(data)
        data, row0 = read_csv(check_path(what, data), units), 2  # line 2 holds the first sample
    if "t" not in data:
        raise InputError(f"{where} must hold 't' and measured channels")
    unknown = sorted(set(data) - {"t", *CHANNELS})
    if unknown:
        raise InputError(f"{where}: unknown channel(s) {unknown}; use {list(CHANNELS)}")
    out: Dict[str, np.ndarray] = {}
    for ch in ("t", *CHANNELS):
        if ch in data:
            v = float_array(f"{what}[{ch!r}]", data[ch], 1)
            if v.ndim != 1 or (ch != "t" and v.shape != out["t"].shape):
                raise InputError(f"{where}: {ch!r} must be 1-D with the shape of 't'")
            bad = np.flatnonzero(~np.isfinite(v))
            if bad.size:
                at = f"line {bad[0] + row0}" if row0 else f"index {bad[0]}"
                raise InputError(f"{where}: {ch!r} is {v[bad[0]]} at {at} ({bad.size} non-finite value(s)); "
                                 "drop or fill those samples")
            out[ch] = v
    t = out["t"]
    if t.size < 2 or (np.diff(t) <= 0).any():
        k = int(np.flatnonzero(np.diff(t) <= 0)[0]) + 1 if t.size >= 2 else 0
        raise InputError(f"{where}: 't' must hold two or more strictly increasing times (s)"
                         + (f"; it does not at {'line ' + str(k + row0) if row0 else 'index ' + str(k)}" if k else ""))
    if len(out) == 1:
        raise InputError(f"{where} holds no measured channel; give any of {list(CHANNELS)}")
    return out


def _data_rms(trials: Sequence[Trial], channels: Sequence[str]) -> Dict[str, float]:
    return {c: float(np.sqrt(np.mean(np.concatenate([tr.data[c] for tr in trials if c in tr.data]) ** 2)))
            for c in channels}


def _misfit(residual_rms: Mapping[str, float], data_rms: Mapping[str, float]) -> str:
    """"" for a fit that explains most of each channel, else what is wrong in a sentence."""
    bad = {c: r / data_rms[c] for c, r in residual_rms.items() if data_rms[c] > 0 and r > MISFIT_FRACTION * data_rms[c]}
    if not bad:
        return ""
    what = ", ".join(f"{c} {100 * f:.0f} %" for c, f in bad.items())
    return (f"the fit does not explain the data: the residual RMS is {what} of the channel's RMS (above "
            f"{100 * MISFIT_FRACTION:.0f} %). Check the units (t in ms read as s?), the burst (rounds, rate, "
            "impulse) and the model; these fitted values mean nothing")


def _trials(data: Any, burst: Any, units: Optional[Mapping[str, str]]) -> List[Trial]:
    """The measured trials: one record, or a list of records of one shooter (each with
    its burst: one for all, or a list)."""
    records = list(data) if isinstance(data, (list, tuple)) else [data]
    if not records:
        raise InputError("`data` is an empty list of trials")
    bursts = list(burst) if isinstance(burst, (list, tuple)) else [burst] * len(records)
    if len(bursts) != len(records):
        raise InputError(f"`burst` gives {len(bursts)} bursts for {len(records)} trials")
    out = []
    for i, (rec, b) in enumerate(zip(records, bursts)):
        if b is not None and not isinstance(b, Burst):
            raise InputTypeError(f"`burst` must be a Burst or a list of them, one per trial, got {type(b).__name__}")
        what = "data" if len(records) == 1 else f"data[{i}]"
        out.append(Trial(_check_data(rec, units, what), Burst() if b is None else b))
    return out


@dataclass(frozen=True, repr=False)
class CalibrationResult(ShortRepr):
    """Fitted values with their uncertainty, and whether the model describes the data.

    Attributes
    ----------
    names : tuple of str
        The fitted values: the shooter's (and shot's) fields, then the trigger offsets
        (``t0``, or ``t0_1``, ``t0_2``... for several trials; s).
    values, stderr : dict name -> float
        Best fit and standard error (units of the field); ``inf`` where the data
        cannot identify the parameter. With a stated noise the standard errors come from
        it, else from the residuals.
    cov, corr : ndarray (k, k)
        Covariance and correlation of the estimates (NaN for unidentifiable ones).
    model : str
        The model fitted: ``"planar"`` or ``"spatial"``, passive or with the aim control
        (:attr:`model_label`).
    residual_rms : dict channel -> float
        RMS of (model - data) per channel over the trials (SI units).
    quality : :class:`~shoulderfire.analyses.fit_quality.Quality`
        The chi-square against the stated noise, the runs test, the autocorrelation.
    correlated : list of (name, name, r)
        The pairs of estimates correlated above 0.95: the data hardly tell them apart.
    at_bound : dict name -> "low" / "high"
        The estimates that ended on a bound of the search.
    misfit : str
        Empty, or why the fit does not describe the data (the goodness-of-fit tests, or a
        residual RMS above a quarter of a channel's RMS); :attr:`plausible` is then False.
    identifiable : bool
        False when the Jacobian is rank deficient (a CalibrationWarning was issued).
    params, burst : the fitted model (``bursts``: one per trial).
    trials, fits : tuple of dict
        Each trial's measured series (SI; ``t`` on the record's clock) and the model's at
        the same times.
    t_end : float
        The model time the fit solved to (s).
    inputs : dict
        What replays the fit: the starting shooter and burst, the fitted fields, bounds,
        noise or weights, offsets and solver options.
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
    trials: Tuple[Dict[str, np.ndarray], ...] = field(repr=False)
    fits: Tuple[Dict[str, np.ndarray], ...] = field(repr=False)
    quality: Quality = field(repr=False)
    weights: Dict[str, float] = field(repr=False)
    bursts: Tuple[Burst, ...] = field(repr=False)
    correlated: List[Tuple[str, str, float]] = field(default_factory=list)
    at_bound: Dict[str, str] = field(default_factory=dict)
    t_end: float = 0.0
    inputs: Dict[str, Any] = field(default_factory=dict, repr=False)
    #: Why the fit does not explain the data ("" when it does).
    misfit: str = ""
    #: Profile-likelihood intervals (:mod:`~shoulderfire.analyses.profile`), by field.
    profiles: Dict[str, Any] = field(default_factory=dict, repr=False)

    @property
    def data(self) -> Dict[str, np.ndarray]:
        """The first trial's measured series (SI)."""
        return self.trials[0]

    @property
    def fitted(self) -> Dict[str, np.ndarray]:
        """The model at the first trial's times (SI)."""
        return self.fits[0]

    @property
    def model(self) -> str:
        return self.params.MODEL

    @property
    def model_label(self) -> str:
        """The model in words: planar or spatial, passive or with the aim control."""
        active = self.params.Kp_theta != 0 or self.params.Kd_theta != 0 or \
            getattr(self.params, "Kp_psi", 0.0) != 0 or getattr(self.params, "Kd_psi", 0.0) != 0
        return f"{self.model}, {'with the aim control' if active else 'passive'}"

    @property
    def offsets(self) -> Dict[str, float]:
        """The fitted trigger offsets (s)."""
        return {n: v for n, v in self.values.items() if is_offset(n)}

    @property
    def plausible(self) -> bool:
        """False when the fit does not describe the data (:attr:`misfit` says why)."""
        return not self.misfit

    def rows(self) -> List[Dict[str, Any]]:
        """One row per fitted value: value, standard error, unit, bound flag (for CSV)."""
        return [{"parameter": n, "value": self.values[n], "stderr": self.stderr[n], "unit": _unit(n),
                 "at_bound": self.at_bound.get(n, "")} for n in self.names]

    def _repr_items(self) -> list:
        return [("fit", ", ".join(f"{n} = {v:.4g} +- {self.stderr[n]:.2g} {_unit(n)}" for n, v in self.values.items())),
                ("model", self.model_label), ("status", self.message), ("identifiable", str(self.identifiable)),
                ("residual RMS (SI)", ", ".join(f"{c} {v:.3g}" for c, v in self.residual_rms.items()))]

    def report(self, source: str = "the data") -> str:
        """The fitted values with their standard errors and units, the goodness of fit,
        and every warning about them."""
        n_tr = len(self.trials)
        lines = [f"Calibration to {source}{f' ({n_tr} trials)' if n_tr > 1 else ''}: {self.message} "
                 f"({self.nfev} model evaluations)", f"  model: {self.model_label}", "",
                 f"  {'param':<10}{'value':>14}{'std. error':>14}  unit"]
        lines += [f"  {r['parameter']:<10}{r['value']:>14.6g}{r['stderr']:>14.3g}  {r['unit']}"
                  + (f"   at its {r['at_bound']} bound" if r["at_bound"] else "") for r in self.rows()]
        lines.append("  residual RMS: " + ", ".join(f"{c} {v:.4g} {CHANNELS[c][1]}"
                                                  for c, v in self.residual_rms.items()))
        lines += self.quality.lines()
        lines += [p.line() for p in self.profiles.values()]
        if self.correlated:
            lines.append("  strongly correlated (|r| > 0.95; the data hardly tell them apart): "
                         + ", ".join(f"{a}-{b} {r:+.3f}" for a, b, r in self.correlated))
        if self.at_bound:
            lines.append(f"  warning: {', '.join(self.at_bound)} ended on a bound of the search; its standard error "
                         "describes the bound, not the data: widen the bound or fix the field")
        if not self.identifiable:
            lines.append("  warning: some parameters are not identifiable from these data (std. error inf)")
        if self.misfit:
            lines.append(f"  warning: {self.misfit}")
        loose = [n for n in self.names if math.isfinite(self.stderr[n]) and self.stderr[n] > abs(self.values[n])
                 and n not in self.offsets]
        if loose:
            lines.append(f"  note: {', '.join(loose)} poorly determined by these data (std. error above the value); "
                         "measure the channel they act on (pitch for K2, C2) or fix them")
        return "\n".join(lines)

    def to_dict(self) -> Dict[str, Any]:
        return {"model": self.model_label, "values": self.values, "stderr": self.stderr, "corr": self.corr.tolist(),
                "cov": self.cov.tolist(), "residual_rms": self.residual_rms, "identifiable": self.identifiable,
                "success": self.success, "message": self.message, "nfev": self.nfev, "misfit": self.misfit,
                "quality": self.quality.to_dict(), "at_bound": self.at_bound, "t_end": self.t_end,
                "correlated": [list(p) for p in self.correlated], "units": {n: _unit(n) for n in self.names},
                "profiles": {n: p.to_dict() for n, p in self.profiles.items()},
                "fitted": {"params": {"model": self.model, **self.params.as_dict()}, "burst": self.burst.as_table()}}

    def profile(self, name: str, level: float = 0.95) -> Any:
        """The profile-likelihood ``level`` interval of the fitted ``name`` against its
        Wald interval (:func:`shoulderfire.analyses.profile.profile`: the other fields
        refitted at each trial value)."""
        from .profile import profile

        return profile(self, name, calibrate, level=level)

    def plot(self, axes: Any = None):
        """Measured (points) against fitted (line), one panel per channel, each with its
        residuals below."""
        from ..plots.plotting import plot_calibration

        return plot_calibration(self, axes=axes)

    def predict(self, output: str = "climb_last", *, n: int = 400, level: float = 0.9, seed: Any = 0,
                range_m: float = 100.0, target: Any = None, threads: Optional[int] = None) -> "Band":
        """The fitted shooter's ``output`` (a registry output, :data:`shoulderfire.OUTPUTS`)
        with its band: ``n`` shooters drawn from the fit's joint normal (the covariance,
        correlations included), each solved; the band is the central ``level`` of their
        outputs (the output's unit). The offsets do not enter."""
        from .prediction import fit_band

        return fit_band(self, output, n=n, level=level, seed=seed, range_m=range_m, target=target, threads=threads)


def _unit(name: str) -> str:
    return "s" if is_offset(name) else UNITS[name]


def calibrate(data: Any, fit: Sequence[str] = ("K1", "C1", "K2", "C2"),
              params: Optional[Params] = None, burst: Any = None,
              bounds: Optional[Mapping[str, Sequence[float]]] = None,
              weights: Optional[Mapping[str, float]] = None, *, noise: Optional[Mapping[str, float]] = None,
              t0: Any = "fit", x0: Optional[Mapping[str, float]] = None,
              rel_step: float = 1e-5, threads: Optional[int] = None, model: Optional[str] = None,
              progress: bool = True, units: Optional[Mapping[str, str]] = None,
              profile: Optional[Sequence[str]] = None, **solve_kw: Any) -> CalibrationResult:
    """Fit parameters to measured recoil displacement, velocity, pitch and/or yaw.

    Parameters
    ----------
    data : str, mapping, or a list of them
        A CSV path or ``{"t": s, "recoil": m, "velocity": m/s, "pitch": rad, "yaw": rad}``
        with any subset of the channels; recoil = x - X0, pitch = theta - theta0, yaw =
        psi - psi0 (positive muzzle to the left; the spatial model, chosen by itself
        when the data have yaw). ``t`` is the record's clock: it may start before the
        trigger (negative times), whose samples see the shooter at rest. A list is
        several trials of one shooter, fitted jointly: shared fields, an offset each.
    fit : sequence of str
        Fields to fit: fields of the model's parameters (the yaw fields e, IT, K3, C3
        with the spatial model, the aim control's gains and delay) and/or ``impulse``,
        ``duration``, ``rate_rpm``, ``barrel_time``; ``t0`` is the offset (see ``t0``).
    t0 : "fit", float or list of float
        The trigger offset (s): the record's time of the first shot. Fitted by default
        (start 0, search +-20 ms, or ``x0``/``bounds`` for ``t0``; ``t0_1``... with
        several trials), or known: one value, or one per trial.
    noise : mapping channel -> float, optional
        The sensors' noise sd (SI: m, m/s, rad). The residuals are weighted by it, the
        standard errors come from it, and the chi-square tests the fit against it.
    weights : mapping channel -> float, optional
        Relative weights instead (1 / the channel's RMS by default); the standard
        errors then come from the residuals and the chi-square is not testable.
    model : {"planar", "spatial"}, optional
        The model; by default that of ``params``, or spatial when ``data`` has yaw.
    progress : bool
        A progress bar of the Jacobian evaluations on stderr when it is a terminal.
    units : mapping column -> unit, optional
        For CSV ``data``: the units of the columns whose header gives none, e.g.
        ``{"t": "ms", "recoil": "mm"}``. A column with no unit anywhere is an error.
    params, burst : optional
        The model for every field not fitted, and the starting point; ``burst`` may be
        a list, one per trial.
    bounds : mapping name -> (low, high), optional
        Default: base / 100 .. base x 100 inside the plausible range
        (:data:`shoulderfire.util.plausible.PLAUSIBLE`; a field whose base is 0, a
        control gain, searches its plausible range).
    x0 : mapping, optional
        Starting values (default: the base values).
    rel_step : float
        Relative forward-difference step of the Jacobian.
    profile : sequence of str, optional
        Fitted fields to give a profile-likelihood 95 % interval (the result's
        ``profiles``; each a few refits of the others). Default: the aim control's delay
        ``tau_c`` when it is fitted (and the residuals are not the solver's alone:
        noise-free data), whose Wald interval the Kd/tau_c trade-off bends; ``()`` for
        none. A Wald interval more than 30 % off its profile is warned.
    **solve_kw
        t_end (default: the last measured time after the earliest offset allowed), rtol
        (default 1e-8), atol, gravity.

    Returns
    -------
    CalibrationResult

    Warns
    -----
    CalibrationWarning
        When the data cannot identify some parameters (rank-deficient Jacobian), an
        estimate ends on a bound, or the fit does not describe the data (the chi-square
        against the stated noise, systematic residuals by the runs test, or a residual
        above a quarter of the channel).
    """
    from scipy.optimize import least_squares

    trials = _trials(data, burst, units)
    params = _model_for(trials, params, model)
    prob = Problem.of(trials, fit, params, t0, bounds, weights, noise, x0, rel_step, threads, solve_kw)
    scale = prob.scale
    with progress_bar(progress, None, "fit", unit="step") as bar:
        def residuals(z: np.ndarray):
            bar.update(1)
            return prob.residuals_and_jacobian(z)[0]

        sol = least_squares(residuals, prob.start / scale, jac=lambda z: prob.residuals_and_jacobian(z)[1],
                            bounds=(prob.lo / scale, prob.hi / scale), x_scale="jac", method="trf")
    return _with_profiles(_result(prob, sol), profile)


def _with_profiles(res: CalibrationResult, names: Optional[Sequence[str]]) -> CalibrationResult:
    """The fit with the profile intervals of ``names`` (None: the delay's, when fitted),
    warned where a Wald interval is off."""
    from dataclasses import replace

    from .profile import WALD_TOLERANCE, profile

    if names is None:
        # The delay's, unless the residuals are the solver's alone (noise-free synthetic
        # data: no noise, no interval to compare).
        exact = set(res.quality.negligible) == set(res.quality.runs)
        names = ("tau_c",) if "tau_c" in res.names and not exact else ()
    elif isinstance(names, str):
        names = [names]
    found = {n: profile(res, n, calibrate) for n in names}
    off = [n for n, p in found.items() if p.disagrees]
    if off:
        warnings.warn(f"the Wald interval of {', '.join(off)} is more than {100 * WALD_TOLERANCE:g} % off its "
                      "profile-likelihood interval "
                      f"(" + "; ".join(found[n].line().strip() for n in off) + "): its standard error, and the "
                      "covariance a population takes from it, misstate the uncertainty", CalibrationWarning,
                      stacklevel=3)
    return replace(res, profiles=found) if found else res


def _result(prob: Problem, sol: Any) -> CalibrationResult:
    """The result of a solved problem: the covariance, the fitted series and every check."""
    names, x_fit = prob.names, sol.x * prob.scale
    bound = at_bounds(names, x_fit, prob.lo, prob.hi)
    for n, side in bound.items():  # on the bound exactly (a gain of 1e-13 is a gain of 0, off)
        x_fit[names.index(n)] = (prob.lo if side == "low" else prob.hi)[names.index(n)]
    r, jz = prob.residuals_and_jacobian(x_fit / prob.scale)
    cov, se, corr, unident, rank = _covariance(r, jz / prob.scale, None if prob.stated_noise else len(names))
    if unident.any():
        warnings.warn(f"the data cannot identify {[n for n, u_ in zip(names, unident) if u_]} "
                      f"(Jacobian rank {rank} of {len(names)}); their standard errors are inf",
                      CalibrationWarning, stacklevel=3)
    offsets = prob.offsets_at(x_fit)
    shared = x_fit[None, :len(prob.shared)]
    fits, bursts = [], []
    for trial, t0 in zip(prob.trials, offsets):
        model = prob.model_channels(trial, shared, t0)[0][0]
        fits.append({c: model[j] for j, c in enumerate(trial.channels)})
        bursts.append(prob.split(x_fit, trial.burst)[1])
    resid = {c: np.concatenate([f[c] - tr.data[c] for f, tr in zip(fits, prob.trials) if c in tr.data])
             for c in prob.channels}
    residual_rms = {c: float(np.sqrt(np.mean(v ** 2))) for c, v in resid.items()}
    data_rms = _data_rms(prob.trials, prob.channels)
    qual = quality(resid, prob.weights, len(names), prob.stated_noise, data_rms)
    if bound:
        warnings.warn(f"{', '.join(f'{n} (at its {side} bound)' for n, side in bound.items())} ended on a bound of "
                      "the search; widen the bound (bounds=..., CLI --bound) or fix the field", CalibrationWarning,
                      stacklevel=3)
    misfit = "; ".join(qual.problems() + ([gross] if (gross := _misfit(residual_rms, data_rms)) else []))
    if misfit:
        if prob.params.Kp_theta or prob.params.Kd_theta:
            # The presets' delay is a population's; a shooter's own can be far from it.
            hint = "" if "tau_c" in names else \
                (f" (the aim control's delay tau_c is held at {prob.params.tau_c:g} s: fit it too, e.g. --fit "
                 f"{','.join(n for n in names if not is_offset(n))},tau_c)")
        else:
            hint = "" if "pitch" not in qual.systematic else \
                " (a shooter who corrects the aim? fit the control too: --control trained with Kp_theta, Kd_theta)"
        misfit += hint
        warnings.warn(misfit, CalibrationWarning, stacklevel=3)
    return CalibrationResult(
        names=names, values=dict(zip(names, x_fit.tolist())), stderr=dict(zip(names, se.tolist())),
        corr=corr, cov=cov, residual_rms=residual_rms, misfit=misfit, quality=qual,
        identifiable=not unident.any(), success=bool(sol.success),
        message=_FIT_STATUS.get(int(sol.status), str(sol.message)), nfev=int(sol.nfev),
        params=prob.split(x_fit, prob.trials[0].burst)[0], burst=bursts[0], bursts=tuple(bursts),
        trials=tuple(tr.data for tr in prob.trials), fits=tuple(fits), weights=dict(prob.weights),
        correlated=correlated_pairs(names, corr), at_bound=bound, t_end=float(prob.solve_kw["t_end"]),
        inputs=_inputs(prob))


def _inputs(prob: Problem) -> Dict[str, Any]:
    """What replays the fit: ``calibrate(**inputs)`` up to the data (the trials'
    series are the result's own)."""
    box = {n: (float(lo), float(hi)) for n, lo, hi in zip(prob.names, prob.lo, prob.hi)}
    return {"fit": list(prob.names), "params": prob.params, "bursts": [tr.burst for tr in prob.trials],
            "bounds": box, "x0": dict(zip(prob.names, prob.start.tolist())),
            ("noise" if prob.stated_noise else "weights"): (
                {c: 1.0 / w for c, w in prob.weights.items()} if prob.stated_noise else dict(prob.weights)),
            "t0": "fit" if any(f is None for f in prob.fixed_offsets) else list(prob.fixed_offsets),
            "rel_step": prob.rel_step, "solve_kw": dict(prob.solve_kw)}


def _model_for(trials: Sequence[Trial], params: Optional[Params], model: Optional[str]) -> Params:
    """The fit's parameters: ``params`` in ``model``, the spatial model when the data
    have yaw and nothing else is asked for; a yaw channel refused by the planar model."""
    yaw = any("yaw" in tr.data for tr in trials)
    if yaw and model is None and (params is None or params.MODEL == "planar"):
        model = "spatial"
    params = model_params(params, model)
    if yaw and params.MODEL != "spatial":
        raise InputError("a measured yaw channel needs the spatial model (model='spatial')")
    return params


def _covariance(r: np.ndarray, jac: np.ndarray, k_dof: Optional[int]
                ) -> Tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, int]:
    """(cov, standard errors, correlations, unidentifiable flags, rank) from the weighted
    residuals ``r`` and the Jacobian ``jac`` (m, k): s^2 (J^T J)^-1 on the identifiable
    subspace of the SVD, with s^2 = 1 (the weights are the stated noise) or, given the
    fitted count ``k_dof``, RSS / (m - k); a parameter that loads on a null direction gets
    an infinite standard error and NaN correlations."""
    m, k = jac.shape
    s2 = 1.0 if k_dof is None else float(r @ r) / max(m - k_dof, 1)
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
