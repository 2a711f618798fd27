"""The output registry: every per-row output an analysis can study, defined once.

Each :class:`Output` says how it is computed from a batch (at a target range where it
depends on one), its SI unit, its label, how plots and tables display it and whether it
is an angle (its spread at a range R is then R (max tan - min tan), the paper's impact
spread). Sensitivity, Monte Carlo, optimisation, plots and the command line all read
this one table; adding an output is one entry here.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Callable, Dict

import numpy as np

from .validation import choice
from .validation import range_m as check_range

if TYPE_CHECKING:  # pragma: no cover
    from .simulation import BatchResult


def impact_offsets(angles: Any, range_m: float) -> np.ndarray:
    """Impact offsets (m) at ``range_m`` (m) of bullets leaving at ``angles`` (rad)
    above the aim line: R tan(angle), no drop, no jump."""
    return check_range(range_m) * np.tan(angles)


def _burst_spread(b: "BatchResult", r: float) -> np.ndarray:
    off = impact_offsets(b.shot_angles, r)
    return off.max(axis=1) - off.min(axis=1)


def _shot_sd(b: "BatchResult", r: float) -> np.ndarray:
    return b.shot_angles.std(axis=1, ddof=1) if b.shot_angles.shape[1] > 1 else np.zeros(len(b))


@dataclass(frozen=True)
class Output:
    """One per-row output of a batch.

    Attributes
    ----------
    name : str
    compute : callable (BatchResult, range_m) -> ndarray (N,)
        The values, in ``unit``; ``range_m`` (m) is used by outputs at the target.
    unit : str
        SI unit of the values.
    label : str
        What it is, for axes and tables.
    display_unit, display_scale : str, float
        Plots and tables show ``display_scale * value`` in ``display_unit``.
    is_angle : bool
        An angle (rad): its spread at range R is R (max tan - min tan).
    signed : bool
        Its sign is a direction: minimising means minimising ``|value|``.
    """

    name: str
    compute: Callable[["BatchResult", float], np.ndarray]
    unit: str
    label: str
    display_unit: str
    display_scale: float
    is_angle: bool
    signed: bool = False

    def __call__(self, batch: "BatchResult", range_m: float = 100.0) -> np.ndarray:
        return np.asarray(self.compute(batch, range_m), dtype=np.float64)

    def display(self, value: float) -> str:
        return f"{self.display_scale * value:.4g} {self.display_unit}"


OUTPUTS: Dict[str, Output] = {o.name: o for o in (
    Output("theta_end", lambda b, r: b.theta_end, "rad", "Pitch at end of firing theta_end", "mrad", 1e3,
           is_angle=True, signed=True),
    Output("peak_pitch", lambda b, r: b.peak_pitch, "rad", "Peak pitch", "mrad", 1e3, is_angle=True),
    Output("peak_recoil", lambda b, r: b.peak_recoil, "m", "Peak recoil", "mm", 1e3, is_angle=False),
    Output("shot_mean", lambda b, r: b.shot_angles.mean(axis=1), "rad", "Mean shot angle", "mrad", 1e3,
           is_angle=True, signed=True),
    Output("shot_spread", lambda b, r: b.shot_angles.max(axis=1) - b.shot_angles.min(axis=1), "rad",
           "Shot angle spread", "mrad", 1e3, is_angle=True),
    Output("shot_sd", _shot_sd, "rad", "Shot angle sd", "mrad", 1e3, is_angle=True),
    Output("burst_spread", _burst_spread, "m", "Burst spread at the target (max - min impact)", "m", 1.0,
           is_angle=False),
    Output("impact", lambda b, r: np.abs(impact_offsets(b.shot_angles, r)).mean(axis=1), "m",
           "Mean |impact offset| at the target", "m", 1.0, is_angle=False),
)}


#: Other spellings accepted for registry outputs.
ALIASES = {"spread": "burst_spread"}


def get(name: object, what: str = "objective") -> Output:
    """The registered output called ``name`` (or an alias), or an InputError listing them."""
    if isinstance(name, str):
        name = ALIASES.get(name, name)
    return OUTPUTS[choice(what, name, sorted(OUTPUTS))]
