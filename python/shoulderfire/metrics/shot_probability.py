"""The probability that a shot hits a target.

The shooter's burst puts shot k at the impact point p_k (MODEL.md's impact point);
the weapon and its ammunition add their own dispersion, a circular normal of sd
``dispersion_mrad`` (independent per shot). The probability that shot k hits is the
integral of that normal over the target: for a rectangle a product of normal CDFs, for a
silhouette (a union of non-overlapping rectangles) a sum of such products, for an
ellipse a one-dimensional integral of normal CDFs (composite Gauss-Legendre after the
substitution x = a sin t, on panels placed where the integrand changes fastest; absolute
error below 1e-9 for any aspect ratio and dispersion), never a sample.
:func:`shot_probability` takes any per-axis sds (the range card's error budget).
"""
from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

import numpy as np
from scipy.special import ndtr

from ..util.errors import InputTypeError
from ..util.validation import float_array
from ..util.validation import range_m as check_range

if TYPE_CHECKING:
    from ..inputs.target import Target

__all__ = ["hit_probability", "shot_probability", "interval", "expected_hits", "any_hit"]

#: Gauss-Legendre nodes per panel of the ellipse integral (11 panels at most).
_NODES = 16
#: Points handled at once by the ellipse integral (bounds its memory: ~25 MB a temporary).
_CHUNK = 16384


def hit_probability(target: "Target", points: Any, range_m: float) -> np.ndarray:
    """Probability that each shot hits ``target`` under the weapon's dispersion alone:
    ``points`` (..., 2) impact points (h, v) in m at ``range_m`` (m) -> probabilities of
    shape (...,)."""
    range_m = check_range(range_m)
    p = float_array("points", points, np.ndim(points)) if np.ndim(points) else np.asarray(points, np.float64)
    if p.shape[-1:] != (2,):
        raise InputTypeError(f"impact points need a last axis of 2 (h, v), got shape {p.shape}")
    s = target.sigma_m(range_m)
    return shot_probability(target, p, s, s)


def shot_probability(target: "Target", points: Any, sd_h: Any, sd_v: Any) -> np.ndarray:
    """Probability that a shot hits when it lands normally about ``points`` (..., 2)
    (h, v in m from the aim point) with sds ``sd_h``, ``sd_v`` (m, >= 0, broadcast
    against points[..., 0]), independent per axis. 0 sd: the point itself."""
    p = np.asarray(points, dtype=np.float64)
    h, v = p[..., 0], p[..., 1]
    sh, sv = np.broadcast_to(np.asarray(sd_h, np.float64), h.shape), np.broadcast_to(
        np.asarray(sd_v, np.float64), h.shape)
    # Extreme sizes overflow or underflow harmlessly here (inf > 1 is a miss); non-finite
    # points come back NaN through `ok`.
    with np.errstate(all="ignore"):
        ok = np.isfinite(h) & np.isfinite(v)
        if target.shape == "ellipse":
            prob = _ellipse(h - target.center_h, v - target.center_v, 0.5 * target.width, 0.5 * target.height, sh, sv)
        else:
            prob = _rectangles(target, p, sh, sv)
        return np.where(ok, np.clip(prob, 0.0, 1.0), np.nan)


def _rectangles(target: "Target", points: np.ndarray, sh: np.ndarray, sv: np.ndarray) -> np.ndarray:
    """P(hit) on a target of rectangles of shots at ``points`` (..., 2) with sds ``sh``,
    ``sv`` (shaped as points[..., 0]): the core's closed form (the sum of :func:`interval`
    products over the parts, eight shots at a time in SIMD lanes)."""
    from .. import _core

    # (A negative or NaN sd is the core's InputError, naming the shot.)
    pts = np.ascontiguousarray(points).reshape(-1, 2)  # no copy for a C-contiguous array
    sds = np.stack([sh, sv], axis=-1).reshape(-1, 2)
    rects = np.ascontiguousarray(target.rectangles(), dtype=np.float64)
    return _core.shot_probabilities(pts, sds, rects).reshape(points.shape[:-1])


def interval(lo: Any, hi: Any, sd: Any) -> np.ndarray:
    """P(lo <= X <= hi) for X ~ N(0, sd^2), elementwise; sd = 0: the indicator of the
    closed interval (a shot on the edge hits)."""
    lo, hi, sd = np.broadcast_arrays(np.asarray(lo, np.float64), np.asarray(hi, np.float64),
                                     np.asarray(sd, np.float64))
    with np.errstate(all="ignore"):
        smooth = ndtr(hi / sd) - ndtr(lo / sd)
    sharp = ((lo <= 0.0) & (hi >= 0.0)).astype(np.float64)
    return np.where(sd > 0, smooth, sharp)


def _ellipse(h: np.ndarray, v: np.ndarray, a: float, b: float, sh: np.ndarray, sv: np.ndarray) -> np.ndarray:
    """P(|(X/a, Y/b)| <= 1) for X ~ N(h, sh^2), Y ~ N(v, sv^2) independent:
    int_{-a}^{a} phi((x - h)/sh)/sh [Phi((y(x) - v)/sv) - Phi((-y(x) - v)/sv)] dx with
    y(x) = b sqrt(1 - x^2/a^2), over the part of [-a, a] within 8 sh of h, in the angle
    t of x = a sin t (which removes the square-root end points). Points with a zero sd
    on either axis take the exact limit (a point test, or a chord).

    Composite Gauss-Legendre (``_NODES`` per panel) on panels whose ends are where the
    integrand changes on a scale finer than the span: h +- 2.5 sh in x (the normal's
    shoulders), and in y the band where the target's edge crosses the shot's
    distribution, y(x) = |v| and |v| +- 8 sv (and 8 sv - |v|, where the band reaches the
    axis). Every panel then holds a smooth piece, whatever the aspect ratio and the
    dispersion: the absolute error is below 1e-9 (tests/metrics/test_shot_probability.py checks 3,000
    random targets with aspect ratios 1e-4 to 1e4 and dispersions 1e-5 to 10 times
    the axes against adaptive quadrature along the long axis, and unequal sds); the
    truncation at 8 sd adds under 2e-15.
    """
    shape = h.shape
    h, v, sh, sv = (np.ravel(x) for x in (h, v, sh, sv))
    out = np.zeros(h.shape)
    smooth = (sh > 0) & (sv > 0)
    # The degenerate limits: a point (both 0) or a chord (one 0) in closed form.
    y_at_h = b * np.sqrt(np.clip(1.0 - (h / a) ** 2, 0.0, None))
    x_at_v = a * np.sqrt(np.clip(1.0 - (v / b) ** 2, 0.0, None))
    point = (h / a) ** 2 + (v / b) ** 2 <= 1.0
    only_v = (sh == 0) & (sv > 0)
    only_h = (sv == 0) & (sh > 0)
    with np.errstate(all="ignore"):
        out = np.where(only_v, interval(-y_at_h - v, y_at_h - v, sv),
                       np.where(only_h, interval(-x_at_v - h, x_at_v - h, sh), point.astype(np.float64)))
    idx = np.flatnonzero(smooth)
    t_gl, w_gl = np.polynomial.legendre.leggauss(_NODES)
    for i in range(0, idx.size, _CHUNK):
        j = idx[i:i + _CHUNK]
        hc, vc = h[j, None], np.abs(v[j, None])  # symmetric in v
        sx, sy = sh[j, None], sv[j, None]
        wx, wy = 8.0 * sx, 8.0 * sy
        lo = np.arcsin(np.clip((hc - wx) / a, -1.0, 1.0))
        hi = np.arcsin(np.clip((hc + wx) / a, -1.0, 1.0))
        ends = [lo, hi] + [np.arcsin(np.clip((hc + k * sx) / a, -1.0, 1.0)) for k in (-2.5, 2.5)]
        for c in ((vc - wy) / b, (vc + wy) / b, (wy - vc) / b, vc / b):
            t = np.arccos(np.clip(c, 0.0, 1.0))
            ends += [t, -t]
        pts = np.sort(np.concatenate([np.clip(e, lo, hi) for e in ends], axis=1), axis=1)
        left, half = pts[:, :-1, None], 0.5 * np.diff(pts, axis=1)[:, :, None]
        t = left + half * (t_gl + 1.0)
        x, y = a * np.sin(t), b * np.cos(t)
        hh, vv, sxx, syy = hc[:, :, None], vc[:, :, None], sx[:, :, None], sy[:, :, None]
        f = np.exp(-0.5 * ((x - hh) / sxx) ** 2) / (sxx * math.sqrt(2 * math.pi)) \
            * (ndtr((y - vv) / syy) - ndtr((-y - vv) / syy)) * a * np.cos(t)
        out[j] = ((f * w_gl).sum(axis=2) * half[:, :, 0]).sum(axis=1)
    return np.clip(out, 0.0, 1.0).reshape(shape)


def expected_hits(prob: np.ndarray) -> np.ndarray:
    """Expected hits per burst (N,) from per-shot probabilities (N, rounds)."""
    return np.asarray(prob).sum(axis=-1)


def any_hit(prob: np.ndarray) -> np.ndarray:
    """P(at least one hit) per burst (N,): shots independent given the burst;
    1 - prod(1 - p) summed in logs, so that small probabilities keep their digits (a
    certain hit, p = 1, gives log 0 = -inf and P = 1)."""
    with np.errstate(divide="ignore"):
        return -np.expm1(np.log1p(-np.asarray(prob)).sum(axis=-1))


#: Where an unfired round "lands" for the hit statistics (m): no target reaches it.
FAR_OFF = 1e30


def unfired_away(points: np.ndarray, solved: Any) -> np.ndarray:
    """Impact points (N, rounds, 2) with the rounds a solved burst did not fire (NaN: its
    operating group short-stroked) sent far off any target (1e30 m, finite so that the
    probabilities stay defined): a burst's hit statistics count them as misses, while a
    failed solve's stay NaN."""
    pts = np.asarray(points)
    unfired = np.isnan(pts).any(axis=-1) & np.asarray(solved, dtype=bool).reshape(-1, *([1] * (pts.ndim - 2)))
    if not unfired.any():
        return pts
    return np.where(unfired[..., None], FAR_OFF, pts)
