"""Profile-likelihood intervals of a fitted value, and whether its Wald interval holds.

The Wald interval, value +- z se, reads the standard error off the curvature of the
chi-square at its minimum: it is right when the chi-square is a parabola in the value over
the interval. A delay is not such a value: the fitted aim control's delay tau_c and its rate
gain Kd_theta trade off (a later correction with more rate gain acts much like an earlier
one with less), so the chi-square is a long, bent valley, and the curvature at its floor
understates how far the value can go. The profile interval follows the valley: at each
trial value of the field the other fields are refitted, and the interval is where the
chi-square has risen by the ``level`` quantile of chi-square with one degree of freedom
(3.84 for 95 %) above its minimum; without a stated noise the rise is in units of the
residual variance chi2_min / dof.
"""
from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field
from typing import Any, Callable, Dict, List, Tuple

from ..util.errors import InputError
from ..util.validation import real

#: A Wald half-width more than this fraction off the profile's, on either side, is flagged.
WALD_TOLERANCE = 0.30


@dataclass(frozen=True)
class Profile:
    """The profile-likelihood interval of one fitted value.

    Attributes
    ----------
    name : str
    value, se : float
        The fitted value and its Wald standard error (the field's unit).
    level : float
    wald, interval : (float, float)
        The Wald interval value -+ z se and the profile interval (the field's unit).
    closed : (bool, bool)
        Whether each end was found; an open end is the search's bound (the data do not
        close the interval there).
    points : list of (value, rise)
        Each refit: the field's value and the chi-square's rise above the minimum.
    """

    name: str
    value: float
    se: float
    level: float
    wald: Tuple[float, float]
    interval: Tuple[float, float]
    closed: Tuple[bool, bool]
    points: List[Tuple[float, float]] = field(default_factory=list)

    @property
    def disagrees(self) -> bool:
        """True when a Wald half-width is more than :data:`WALD_TOLERANCE` off the
        profile's on either side (or the profile is open where the Wald interval is not)."""
        if not math.isfinite(self.se):
            return True
        for k, (w, p) in enumerate(zip(self.wald, self.interval)):
            hw, hp = abs(w - self.value), abs(p - self.value)
            if not self.closed[k] or hp == 0 or abs(hw / hp - 1.0) > WALD_TOLERANCE:
                return True
        return False

    def line(self) -> str:
        lo, hi = self.interval
        ends = f"{'' if self.closed[0] else '<= '}{lo:.4g} to {hi:.4g}{'' if self.closed[1] else ' (open)'}"
        text = (f"  profile {100 * self.level:g} % interval of {self.name}: {ends} (Wald {self.wald[0]:.4g} to "
                f"{self.wald[1]:.4g})")
        if self.disagrees:
            text += (f"; the Wald interval is more than {100 * WALD_TOLERANCE:g} % off the profile: trust the "
                     "profile")
        return text

    def to_dict(self) -> Dict[str, Any]:
        return {"value": self.value, "se": self.se, "level": self.level, "wald": list(self.wald),
                "interval": list(self.interval), "closed": list(self.closed), "disagrees": self.disagrees,
                "points": [list(p) for p in self.points]}


def profile(fit: Any, name: str, refit: Callable[..., Any], *, level: float = 0.95,
            max_refits: int = 40) -> Profile:
    """The profile-likelihood ``level`` interval of ``fit``'s fitted ``name`` (a field of
    the shooter: a stiffness, a gain, the delay tau_c), each trial value a refit of the
    other fields from the fit's own start (``fit.inputs``) by ``refit`` (``calibrate``:
    :meth:`~shoulderfire.analyses.calibration.CalibrationResult.profile` passes it), at most ``max_refits`` refits."""
    from scipy.optimize import brentq
    from scipy.stats import chi2 as chi2_dist
    from scipy.stats import norm

    if name not in fit.names or name in fit.offsets:
        raise InputError(f"{name!r} is not a fitted field of this fit (fitted: "
                         f"{', '.join(n for n in fit.names if n not in fit.offsets)})", field="name")
    if name not in fit.params.FIELDS:
        raise InputError(f"a profile takes a field of the shooter ({name!r} is the burst's)", field="name")
    level = real("level", level)
    if not 0 < level < 1:
        raise InputError(f"`level` must be in (0, 1), got {level:g}", field="level")
    inputs = fit.inputs
    from .fit_problem import is_offset

    # The other fields refitted; the trigger offsets are refitted by ``t0`` (as the fit did),
    # every one starting from the fit's value.
    others = [n for n in inputs["fit"] if n != name and not is_offset(n)]
    value, se = float(fit.values[name]), float(fit.stderr[name])
    lo_b, hi_b = inputs["bounds"][name]
    chi2_min, dof = fit.quality.chi2, fit.quality.dof
    unit = 1.0 if fit.quality.stated_noise else chi2_min / dof
    q = float(chi2_dist.ppf(level, 1))
    kw = {k: inputs[k] for k in ("noise", "weights") if k in inputs}
    data = list(fit.trials) if len(fit.trials) > 1 else fit.trials[0]
    bursts = list(inputs["bursts"]) if len(inputs["bursts"]) > 1 else inputs["bursts"][0]  # one per trial
    seen: Dict[float, float] = {}

    def rise(v: float) -> float:
        if v in seen:
            return seen[v]
        if len(seen) >= max_refits:
            raise InputError(f"the profile of {name} took more than {max_refits} refits (max_refits)")
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # a refit far out misfits by design
            res = refit(data, fit=others, params=fit.params.replace(**{name: v}), burst=bursts,
                            bounds={n: b for n, b in inputs["bounds"].items() if n != name},
                            x0={n: v for n, v in fit.values.items() if n != name}, t0=inputs["t0"],
                            rel_step=inputs["rel_step"], progress=False, profile=(), **kw, **inputs["solve_kw"])
        seen[v] = max(res.quality.chi2 - chi2_min, 0.0) / unit
        return seen[v]

    step = se if math.isfinite(se) and se > 0 else 0.1 * max(abs(value), 1e-6)
    ends, closed = [], []
    for side, bound in ((-1.0, lo_b), (1.0, hi_b)):
        inner, k, found = value, 1.0, None
        while True:
            v = value + side * k * step
            if (v - bound) * side >= 0:  # past the search's bound: try the bound itself
                v = bound
            r = rise(v)
            if r >= q:
                found = brentq(lambda x: rise(x) - q, min(inner, v), max(inner, v), xtol=1e-3 * step, maxiter=12)
                break
            if v == bound:
                break
            inner, k = v, 2.0 * k
        ends.append(found if found is not None else float(bound))
        closed.append(found is not None)
    z = float(norm.ppf((1 + level) / 2))
    return Profile(name=name, value=value, se=se, level=level, wald=(value - z * se, value + z * se),
                   interval=(ends[0], ends[1]), closed=(closed[0], closed[1]), points=sorted(seen.items()))
