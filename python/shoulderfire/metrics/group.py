"""Group statistics of impacts on a target face, the way a range engineer reports a
burst: mean point of impact (MPI), horizontal and vertical sd, mean radius, R50 and
R90 about the MPI, extreme spread. Every function takes impact points of shape
(N, rounds, 2) -- N bursts, (h, v) in m, h positive to the shooter's right -- and
returns one value per burst; :func:`burst_group` gathers them for one burst.
"""
from __future__ import annotations

from typing import Dict

import numpy as np

#: Rows of bursts handled at once by :func:`extreme_spread` (bounds its memory).
_CHUNK = 65536


def _points(points: np.ndarray) -> np.ndarray:
    p = np.asarray(points, dtype=np.float64)
    if p.ndim != 3 or p.shape[2] != 2:
        raise ValueError(f"impact points need shape (N, rounds, 2), got {p.shape}")
    return p


def mpi(points: np.ndarray) -> np.ndarray:
    """Mean point of impact (N, 2): (h, v) in m."""
    return _points(points).mean(axis=1)


def sd(points: np.ndarray) -> np.ndarray:
    """Horizontal and vertical sd (N, 2) of each burst's impacts (m; ddof 1, 0 for one round)."""
    p = _points(points)
    return p.std(axis=1, ddof=1) if p.shape[1] > 1 else np.zeros((p.shape[0], 2))


def radii(points: np.ndarray) -> np.ndarray:
    """Distance (N, rounds) of each impact from its burst's MPI (m)."""
    p = _points(points)
    return np.hypot(*np.moveaxis(p - p.mean(axis=1, keepdims=True), 2, 0))


def mean_radius(points: np.ndarray) -> np.ndarray:
    """Mean distance of the impacts from the MPI (N,) (m)."""
    return radii(points).mean(axis=1)


def radius_quantile(points: np.ndarray, q: float) -> np.ndarray:
    """The radius about the MPI holding the fraction ``q`` of each burst's impacts (N,)
    (m): numpy's linear-interpolation quantile of :func:`radii` (R50: q = 0.5)."""
    return np.quantile(radii(points), q, axis=1)


def extreme_spread(points: np.ndarray) -> np.ndarray:
    """Largest distance between two impacts of each burst (N,) (m); 0 for one round."""
    p = _points(points)
    n, rounds = p.shape[:2]
    out = np.zeros(n)
    for a in range(0, n, _CHUNK):
        q = p[a:a + _CHUNK]
        best = np.zeros(len(q))
        for k in range(rounds - 1):
            d = np.hypot(*np.moveaxis(q[:, k + 1:] - q[:, k:k + 1], 2, 0))
            best = np.maximum(best, d.max(axis=1))
        out[a:a + _CHUNK] = best
    return out


def burst_group(points: np.ndarray) -> Dict[str, float]:
    """The group statistics of one burst (``points`` of shape (1, rounds, 2), m)."""
    p = _points(points)[:1]
    (mh, mv), (sh, sv) = mpi(p)[0], sd(p)[0]
    return {"mpi_h": float(mh), "mpi_v": float(mv), "sd_h": float(sh), "sd_v": float(sv),
            "mean_radius": float(mean_radius(p)[0]), "r50": float(radius_quantile(p, 0.5)[0]),
            "r90": float(radius_quantile(p, 0.9)[0]), "extreme_spread": float(extreme_spread(p)[0])}
