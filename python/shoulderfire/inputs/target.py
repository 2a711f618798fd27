"""A target at the range and the probability that each shot hits it.

The shooter's burst puts shot k at the impact point p_k (MODEL.md's impact point);
the weapon and its ammunition add their own dispersion, a circular normal of sd
``dispersion_mrad`` (independent per shot). The probability that shot k hits is the
integral of that normal over the target: for a rectangle a product of normal CDFs,
for an ellipse a one-dimensional integral of normal CDFs (composite Gauss-Legendre after
the substitution x = a sin t, on panels placed where the integrand changes fastest;
absolute error below 1e-9 for any aspect ratio and dispersion), never a sample.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Dict

import numpy as np
from scipy.special import ndtr

from ..util.errors import InputTypeError
from ..util.validation import checked_keywords, choice, float_array, real

SHAPES = ("rectangle", "ellipse")
#: Gauss-Legendre nodes per panel of the ellipse integral (11 panels at most).
_NODES = 16
#: Points handled at once by the ellipse integral (bounds its memory: ~25 MB a temporary).
_CHUNK = 16384


@checked_keywords
@dataclass(frozen=True)
class Target:
    """A rectangle or an ellipse on the target face, square to the aim line.

    Parameters
    ----------
    width, height : float
        Full width and height (m); the ellipse's axes are these diameters.
    shape : {"rectangle", "ellipse"}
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

    def __post_init__(self) -> None:
        object.__setattr__(self, "width", real("width", self.width, positive=True))
        object.__setattr__(self, "height", real("height", self.height, positive=True))
        object.__setattr__(self, "shape", choice("shape", self.shape, SHAPES))
        object.__setattr__(self, "center_h", real("center_h", self.center_h))
        object.__setattr__(self, "center_v", real("center_v", self.center_v))
        object.__setattr__(self, "dispersion_mrad", real("dispersion_mrad", self.dispersion_mrad, low=0.0))
        from ..util import plausible

        plausible.check({"width": self.width, "height": self.height, "dispersion_mrad": self.dispersion_mrad},
                        "Target", stacklevel=5)

    def describe(self) -> str:
        """One line: shape, size, centre and dispersion with units."""
        where = "" if (self.center_h, self.center_v) == (0.0, 0.0) else \
            f" centred {self.center_h:g} m right, {self.center_v:g} m up of the aim"
        return (f"{self.shape} {self.width:g} m x {self.height:g} m{where}; weapon dispersion "
                f"{self.dispersion_mrad:g} mrad")

    def as_dict(self) -> Dict[str, Any]:
        return {"width": self.width, "height": self.height, "shape": self.shape, "center_h": self.center_h,
                "center_v": self.center_v, "dispersion_mrad": self.dispersion_mrad}

    def sigma_m(self, range_m: float) -> float:
        """The weapon dispersion's sd on the target face at ``range_m`` (m)."""
        return range_m * 1e-3 * self.dispersion_mrad

    def hit_probability(self, points: Any, range_m: float) -> np.ndarray:
        """Probability that each shot hits: ``points`` (..., 2) impact points (h, v) in m
        at ``range_m`` (m) -> probabilities of shape (...,)."""
        from ..util.validation import range_m as check_range

        range_m = check_range(range_m)
        p = float_array("points", points, np.ndim(points)) if np.ndim(points) else np.asarray(points, np.float64)
        if p.shape[-1:] != (2,):
            raise InputTypeError(f"impact points need a last axis of 2 (h, v), got shape {p.shape}")
        # Extreme sizes overflow or underflow harmlessly here (inf > 1 is a miss); non-finite
        # points come back NaN through `ok`.
        with np.errstate(all="ignore"):
            return self._probability(p[..., 0] - self.center_h, p[..., 1] - self.center_v, range_m)

    def _probability(self, h: np.ndarray, v: np.ndarray, range_m: float) -> np.ndarray:
        a, b, s = 0.5 * self.width, 0.5 * self.height, self.sigma_m(range_m)
        ok = np.isfinite(h) & np.isfinite(v)
        if s == 0.0:
            inside = (np.abs(h) <= a) & (np.abs(v) <= b) if self.shape == "rectangle" \
                else (h / a) ** 2 + (v / b) ** 2 <= 1.0
            return np.where(ok, inside.astype(np.float64), np.nan)
        if self.shape == "rectangle":
            prob = (ndtr((a - h) / s) - ndtr((-a - h) / s)) * (ndtr((b - v) / s) - ndtr((-b - v) / s))
        else:
            prob = _ellipse(h.ravel(), v.ravel(), a, b, s).reshape(h.shape)
        return np.where(ok, prob, np.nan)


def _ellipse(h: np.ndarray, v: np.ndarray, a: float, b: float, s: float) -> np.ndarray:
    """P(|(X/a, Y/b)| <= 1) for X ~ N(h, s^2), Y ~ N(v, s^2) independent:
    int_{-a}^{a} phi((x - h)/s)/s [Phi((y(x) - v)/s) - Phi((-y(x) - v)/s)] dx with
    y(x) = b sqrt(1 - x^2/a^2), over the part of [-a, a] within 8 s of h, in the angle
    t of x = a sin t (which removes the square-root end points).

    Composite Gauss-Legendre (``_NODES`` per panel) on panels whose ends are where the
    integrand changes on a scale finer than the span: h +- 2.5 s in x (the normal's
    shoulders), and in y the band where the target's edge crosses the shot's
    distribution, y(x) = |v| and |v| +- 8 s (and 8 s - |v|, where the band reaches the
    axis). Every panel then holds a smooth piece, whatever the aspect ratio and the
    dispersion: the absolute error is below 1e-9 (tests/metrics/test_group.py checks 3,000
    random targets with aspect ratios 1e-4 to 1e4 and dispersions 1e-5 to 10 times
    the axes against adaptive quadrature along the long axis); the truncation at
    8 sd adds under 2e-15.
    """
    t_gl, w_gl = np.polynomial.legendre.leggauss(_NODES)
    out = np.zeros(h.shape)
    width = 8.0 * s
    for i in range(0, h.size, _CHUNK):
        hc, vc = h[i:i + _CHUNK, None], np.abs(v[i:i + _CHUNK, None])  # symmetric in v
        lo = np.arcsin(np.clip((hc - width) / a, -1.0, 1.0))
        hi = np.arcsin(np.clip((hc + width) / a, -1.0, 1.0))
        ends = [lo, hi] + [np.arcsin(np.clip((hc + k * s) / a, -1.0, 1.0)) for k in (-2.5, 2.5)]
        for c in ((vc - width) / b, (vc + width) / b, (width - vc) / b, vc / b):
            t = np.arccos(np.clip(c, 0.0, 1.0))
            ends += [t, -t]
        pts = np.sort(np.concatenate([np.clip(e, lo, hi) for e in ends], axis=1), axis=1)
        left, half = pts[:, :-1, None], 0.5 * np.diff(pts, axis=1)[:, :, None]
        t = left + half * (t_gl + 1.0)
        x, y = a * np.sin(t), b * np.cos(t)
        hh, vv = hc[:, :, None], vc[:, :, None]
        f = np.exp(-0.5 * ((x - hh) / s) ** 2) / (s * math.sqrt(2 * math.pi)) \
            * (ndtr((y - vv) / s) - ndtr((-y - vv) / s)) * a * np.cos(t)
        out[i:i + _CHUNK] = ((f * w_gl).sum(axis=2) * half[:, :, 0]).sum(axis=1)
    return np.clip(out, 0.0, 1.0)


def expected_hits(prob: np.ndarray) -> np.ndarray:
    """Expected hits per burst (N,) from per-shot probabilities (N, rounds)."""
    return np.asarray(prob).sum(axis=-1)


def any_hit(prob: np.ndarray) -> np.ndarray:
    """P(at least one hit) per burst (N,): shots independent given the burst;
    1 - prod(1 - p) summed in logs, so that small probabilities keep their digits (a
    certain hit, p = 1, gives log 0 = -inf and P = 1)."""
    with np.errstate(divide="ignore"):
        return -np.expm1(np.log1p(-np.asarray(prob)).sum(axis=-1))
