"""A target at the range: its shape, size, aim offset and the weapon's dispersion.

What the target is, as the user gives it; the probability that a shot hits it is
computed in :mod:`shoulderfire.metrics.shot_probability`.

Named targets (:data:`shoulderfire.inputs.target.TARGETS`, :meth:`Target.named`): stepped silhouettes of a standing
and a kneeling man. Their outlines are this package's assumption (see :data:`SILHOUETTES`).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Dict, Optional, Tuple

import numpy as np

from ..util.errors import InputError
from ..util.validation import checked_keywords, choice, float_array, real

SHAPES = ("rectangle", "ellipse", "silhouette")

#: Stepped silhouettes: rectangles (h_lo, h_hi, v_lo, v_hi) in m, relative to the point
#: of aim on the figure (the centre of its area, where doctrine aims: "centre of visible
#: mass"). ASSUMED outlines with the overall sizes small-arms effectiveness studies use
#: for a man: standing 0.50 m x 1.72 m (legs 0.40 m wide, torso 0.50 m, head 0.22 m);
#: kneeling 0.50 m x 1.00 m, the size of the US Army's E-type silhouette (19.5 x 40 in,
#: FM 3-22.9), with a 0.22 m x 0.26 m head. No national target is reproduced exactly:
#: give your own rectangles for a requirement (``Target(shape="silhouette", parts=...)``).
SILHOUETTES: Dict[str, Tuple[Tuple[float, float, float, float], ...]] = {}


def _centred(parts: Tuple[Tuple[float, float, float, float], ...]) -> Tuple[Tuple[float, float, float, float], ...]:
    """The parts shifted so that the centre of their area is at (0, 0)."""
    area = [(h1 - h0) * (v1 - v0) for h0, h1, v0, v1 in parts]
    ch = sum(a * (h0 + h1) / 2 for a, (h0, h1, _, _) in zip(area, parts)) / sum(area)
    cv = sum(a * (v0 + v1) / 2 for a, (_, _, v0, v1) in zip(area, parts)) / sum(area)
    return tuple((round(h0 - ch, 6), round(h1 - ch, 6), round(v0 - cv, 6), round(v1 - cv, 6))
                 for h0, h1, v0, v1 in parts)


SILHOUETTES["standing"] = _centred(((-0.20, 0.20, 0.00, 0.80), (-0.25, 0.25, 0.80, 1.46), (-0.11, 0.11, 1.46, 1.72)))
SILHOUETTES["kneeling"] = _centred(((-0.25, 0.25, 0.00, 0.74), (-0.11, 0.11, 0.74, 1.00)))
@checked_keywords
@dataclass(frozen=True)
class Target:
    """A rectangle or an ellipse on the target face, square to the aim line.

    Parameters
    ----------
    width, height : float
        Full width and height (m); the ellipse's axes are these diameters. A
        silhouette's are its bounding box's (derived from ``parts``).
    shape : {"rectangle", "ellipse", "silhouette"}
    parts : tuple of (h_lo, h_hi, v_lo, v_hi), optional
        A silhouette's non-overlapping rectangles (m) relative to its point of aim
        (the target's ``center_h``, ``center_v``); :meth:`named` gives the standard ones.
    center_h, center_v : float
        The target's centre relative to the aim point (m): h to the shooter's right,
        v up. The default aims at the centre.
    dispersion_mrad : float
        The weapon and ammunition's own dispersion: sd of a circular normal per shot
        (mrad; 0 = none, the shot lands on its impact point). At range R its sd on
        the target is R x dispersion (small angles).
    """

    width: float = 0.5
    height: float = 1.0
    shape: str = "rectangle"
    center_h: float = 0.0
    center_v: float = 0.0
    dispersion_mrad: float = 0.0
    parts: Optional[Tuple[Tuple[float, float, float, float], ...]] = None
    name: str = ""

    def __post_init__(self) -> None:
        object.__setattr__(self, "shape", choice("shape", self.shape, SHAPES))
        if self.shape == "silhouette":
            parts = _parts(self.parts)
            object.__setattr__(self, "parts", parts)
            object.__setattr__(self, "width", max(p[1] for p in parts) - min(p[0] for p in parts))
            object.__setattr__(self, "height", max(p[3] for p in parts) - min(p[2] for p in parts))
        elif self.parts is not None:
            raise InputError(f"`parts` is only used with shape='silhouette', not {self.shape!r}")
        object.__setattr__(self, "width", real("width", self.width, positive=True))
        object.__setattr__(self, "height", real("height", self.height, positive=True))
        object.__setattr__(self, "center_h", real("center_h", self.center_h))
        object.__setattr__(self, "center_v", real("center_v", self.center_v))
        object.__setattr__(self, "dispersion_mrad", real("dispersion_mrad", self.dispersion_mrad, low=0.0))
        from ..util import plausible

        plausible.check({"width": self.width, "height": self.height, "dispersion_mrad": self.dispersion_mrad},
                        "Target", stacklevel=5)

    @classmethod
    def named(cls, name: str, **kw: Any) -> "Target":
        """A named target of :data:`shoulderfire.inputs.target.TARGETS` (``"standing"``, ``"kneeling"``); ``kw``
        sets the other fields (``dispersion_mrad``, ``center_v``, ...)."""
        from ..util.validation import did_you_mean

        if not isinstance(name, str) or name not in TARGETS:
            raise InputError(f"`target`: unknown target {name!r}{did_you_mean(str(name), tuple(TARGETS))}; "
                             f"named targets: {tuple(TARGETS)}")
        return cls(**{**TARGETS[name], **kw})

    def describe(self) -> str:
        """One line: shape, size, centre and dispersion with units."""
        where = "" if (self.center_h, self.center_v) == (0.0, 0.0) else \
            f" centred {self.center_h:g} m right, {self.center_v:g} m up of the aim"
        what = f"{self.name} silhouette" if self.name else self.shape
        return (f"{what} {self.width:g} m x {self.height:g} m{where}; weapon dispersion "
                f"{self.dispersion_mrad:g} mrad")

    def as_dict(self) -> Dict[str, Any]:
        out: Dict[str, Any] = {"width": self.width, "height": self.height, "shape": self.shape,
                               "center_h": self.center_h, "center_v": self.center_v,
                               "dispersion_mrad": self.dispersion_mrad}
        if self.name:  # a named outline: its name reproduces it
            out = {"name": self.name, "center_h": self.center_h, "center_v": self.center_v,
                   "dispersion_mrad": self.dispersion_mrad}
        elif self.parts is not None:
            out["parts"] = [list(p) for p in self.parts]
        return out

    def rectangles(self) -> np.ndarray:
        """The target as rectangles (M, 4) of (h_lo, h_hi, v_lo, v_hi) in m relative to
        the aim point (the ellipse has none: it raises)."""
        if self.shape == "ellipse":
            raise InputError("an ellipse is not a union of rectangles")
        parts = self.parts if self.parts is not None else \
            ((-0.5 * self.width, 0.5 * self.width, -0.5 * self.height, 0.5 * self.height),)
        return np.array(parts, dtype=np.float64) + np.array([self.center_h, self.center_h, self.center_v,
                                                             self.center_v])

    def sigma_m(self, range_m: float) -> float:
        """The weapon dispersion's sd on the target face at ``range_m`` (m)."""
        return range_m * 1e-3 * self.dispersion_mrad


def _parts(parts: Any) -> Tuple[Tuple[float, float, float, float], ...]:
    """A silhouette's rectangles, checked: each (h_lo < h_hi, v_lo < v_hi), finite, and
    no two overlapping (the hit probability is their sum)."""
    if parts is None:
        raise InputError("shape 'silhouette' needs `parts`: rectangles (h_lo, h_hi, v_lo, v_hi) in m, or use "
                         f"Target.named({tuple(TARGETS)})")
    arr = float_array("parts", parts, 2)
    if arr.shape[1] != 4 or arr.shape[0] == 0:
        raise InputError(f"`parts` must be rectangles (h_lo, h_hi, v_lo, v_hi), got shape {arr.shape}")
    if not np.all((arr[:, 1] > arr[:, 0]) & (arr[:, 3] > arr[:, 2])):
        raise InputError("`parts`: every rectangle needs h_lo < h_hi and v_lo < v_hi (m)")
    for i in range(len(arr)):
        for j in range(i):
            a, b = arr[i], arr[j]
            if min(a[1], b[1]) > max(a[0], b[0]) and min(a[3], b[3]) > max(a[2], b[2]):
                raise InputError(f"`parts`: rectangles {j} and {i} overlap (a silhouette's parts must not)")
    return tuple((float(r[0]), float(r[1]), float(r[2]), float(r[3])) for r in arr)


#: Named targets: the keywords of :class:`Target` for each (the silhouettes of
#: :data:`SILHOUETTES`).
TARGETS: Dict[str, Dict[str, Any]] = {name: {"shape": "silhouette", "parts": parts, "name": name}
                                      for name, parts in SILHOUETTES.items()}
