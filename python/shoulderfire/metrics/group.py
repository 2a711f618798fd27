"""Group statistics of impacts on a target face, the way a range engineer reports a
burst: mean point of impact (MPI), horizontal and vertical sd, mean radius, R50 and
R90 about the MPI, extreme spread. Every function takes impact points of shape
(N, rounds, 2) -- N bursts, (h, v) in m, h positive to the shooter's right -- and
returns one value per burst; :func:`burst_group` gathers them for one burst.

Each statistic is taken **over the rounds fired**: a NaN point is a round the burst did
not fire (its operating group short-stroked, or the solve ended first) and is left out,
so that a burst that fired n of its rounds is the burst of those n rounds. With one round
fired the spreads (sd, ES, radii) are 0; with none every statistic here is NaN (there is
no group). The per-shot value functions (:func:`fired_mean`, :func:`fired_sd`,
:func:`fired_spread`) follow the same rule for any (N, rounds) values, e.g. shot angles.
"""
from __future__ import annotations

from typing import Dict, Optional

import numpy as np


def _points(points: np.ndarray) -> np.ndarray:
    return _points_fired(points)[0]


def _impact_points(points: np.ndarray) -> np.ndarray:
    p = np.asarray(points, dtype=np.float64)
    if p.ndim != 3 or p.shape[2] != 2:
        raise ValueError(f"impact points need shape (N, rounds, 2), got {p.shape}")
    return p


def _points_fired(points: np.ndarray) -> "tuple[np.ndarray, Optional[np.ndarray]]":
    """The points, each unfired round NaN on both axes (a planar burst's h is 0 for every
    round), and the (N, rounds) mask of the rounds fired; None for it when every round was
    (the fixed-rate case, decided by one scan)."""
    p = _impact_points(points)
    if not np.isnan(p).any():  # one scan decides the fixed-rate case
        return p, None
    unfired = np.asarray(np.isnan(p).any(axis=2))
    return np.where(unfired[:, :, None], np.nan, p), np.logical_not(unfired)


def _values(values: np.ndarray) -> np.ndarray:
    v = np.asarray(values, dtype=np.float64)
    if v.ndim != 2:
        raise ValueError(f"per-shot values need shape (N, rounds), got {v.shape}")
    return v


def fired_mean(values: np.ndarray) -> np.ndarray:
    """The mean over each row's fired rounds (N,) of ``values`` (N, rounds); NaN for none."""
    v = _values(values)
    ok = np.isfinite(v)
    if ok.all():  # every round fired (the fixed-rate case): the plain mean, no masks
        return v.mean(axis=1) if v.shape[1] else np.full(v.shape[0], np.nan)
    n = ok.sum(axis=1)
    total = np.where(ok, v, 0.0).sum(axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(n > 0, total / np.maximum(n, 1), np.nan)


def fired_sd(values: np.ndarray) -> np.ndarray:
    """The sd (ddof 1) over each row's fired rounds (N,); 0 for one round, NaN for none."""
    v = _values(values)
    ok = np.isfinite(v)
    n = ok.sum(axis=1)
    dev = np.where(ok, v - fired_mean(v)[:, None], 0.0)
    ss = (dev * dev).sum(axis=1)
    return np.where(n > 1, np.sqrt(ss / np.maximum(n - 1, 1)), np.where(n == 1, 0.0, np.nan))


def fired_spread(values: np.ndarray) -> np.ndarray:
    """max - min over each row's fired rounds (N,); 0 for one round, NaN for none."""
    v = _values(values)
    ok = np.isfinite(v)
    if ok.all() and v.shape[1]:  # every round fired: no masks
        return v.max(axis=1) - v.min(axis=1)
    hi = np.where(ok, v, -np.inf).max(axis=1, initial=-np.inf)
    lo = np.where(ok, v, np.inf).min(axis=1, initial=np.inf)
    return np.where(ok.any(axis=1), hi - lo, np.nan)


def columns(points: np.ndarray) -> np.ndarray:
    """MPI h, MPI v, mean radius and extreme spread (N, 4) of each burst, in m, over the
    rounds fired (a round with a NaN coordinate was not): the core's one pass per burst
    (``_core.group_columns``). The spreads are 0 for one round fired, every value NaN for none."""
    from .. import _core

    return _core.group_columns(np.ascontiguousarray(_impact_points(points)))


def mpi(points: np.ndarray) -> np.ndarray:
    """Mean point of impact (N, 2): (h, v) in m, over the rounds fired."""
    return columns(points)[:, :2]


def sd(points: np.ndarray) -> np.ndarray:
    """Horizontal and vertical sd (N, 2) of each burst's impacts (m; ddof 1, 0 for one round)."""
    p = _points(points)
    return np.stack([fired_sd(p[..., 0]), fired_sd(p[..., 1])], axis=-1)


def radii(points: np.ndarray) -> np.ndarray:
    """Distance (N, rounds) of each impact from its burst's MPI (m); NaN for an unfired round."""
    p = _points(points)
    return np.hypot(*np.moveaxis(p - mpi(p)[:, None, :], 2, 0))


def mean_radius(points: np.ndarray) -> np.ndarray:
    """Mean distance of the impacts from the MPI (N,) (m)."""
    return columns(points)[:, 2]


def radius_quantile(points: np.ndarray, q: float) -> np.ndarray:
    """The radius about the MPI holding the fraction ``q`` of each burst's impacts (N,)
    (m): numpy's linear-interpolation quantile of :func:`radii` over the rounds fired
    (R50: q = 0.5)."""
    r = radii(points)
    n = np.isfinite(r).sum(axis=1)
    ordered = np.sort(r, axis=1)  # NaN (unfired) sort last
    pos = q * np.maximum(n - 1, 0)
    lo = np.floor(pos).astype(np.int64)
    hi = np.minimum(lo + 1, np.maximum(n - 1, 0))
    rows = np.arange(r.shape[0])
    a, b = ordered[rows, lo], ordered[rows, hi]
    return np.where(n > 0, a + (pos - lo) * (b - a), np.nan)


def extreme_spread(points: np.ndarray) -> np.ndarray:
    """Largest distance between two impacts of each burst (N,) (m); 0 for one round, NaN for none."""
    return columns(points)[:, 3]


def burst_group(points: np.ndarray) -> Dict[str, float]:
    """The group statistics of one burst (``points`` of shape (1, rounds, 2), m), over its
    rounds fired."""
    p = _points(points)[:1]
    (mh, mv, radius, spread), (sh, sv) = columns(p)[0], sd(p)[0]
    return {"mpi_h": float(mh), "mpi_v": float(mv), "sd_h": float(sh), "sd_v": float(sv),
            "mean_radius": float(radius), "r50": float(radius_quantile(p, 0.5)[0]),
            "r90": float(radius_quantile(p, 0.9)[0]), "extreme_spread": float(spread)}
