"""A mergeable quantile sketch with a relative-accuracy guarantee (the DDSketch
idea): values fall into logarithmic bins, so a sketch is just integer counts per
bin. Merging adds counts, so the result does not depend on how the data were
chunked or in which order chunks arrive, and memory is bounded by the number of
occupied bins, not by the number of values.

Written here (30 lines of numpy) rather than taken from the `ddsketch` package
because that one adds values one at a time in Python, far too slow for 10^7."""
from __future__ import annotations

import math
from typing import Tuple

import numpy as np


class _Histogram:
    """Integer counts per integer key, merged lazily: new (keys, counts) pairs wait in a
    list and are summed (np.unique) only when read or when many have piled up, so that
    merging thousands of block sketches costs one sort of them all, not one per block.
    Counts are exact integers, so the result is the same whenever they are summed."""

    _FLUSH_AT = 1 << 21  # pending entries

    def _init_counts(self) -> None:
        self._keys = np.empty(0, dtype=np.int64)
        self._counts = np.empty(0, dtype=np.int64)
        self._pending: list = []
        self._n_pending = 0

    def _add_counts(self, keys: np.ndarray, counts: np.ndarray) -> None:
        self._pending.append((keys, counts))
        self._n_pending += keys.size
        if self._n_pending >= self._FLUSH_AT:
            self._flush()

    def _merge_histogram(self, other: "_Histogram") -> None:
        """Add another histogram's counts (its summed and pending ones) without summing now."""
        for keys, counts in ((other._keys, other._counts), *other._pending):
            if keys.size:
                self._add_counts(keys, counts)

    def _flush(self) -> None:
        if self._pending:
            keys = np.concatenate([self._keys, *(k for k, _ in self._pending)])
            counts = np.concatenate([self._counts, *(c for _, c in self._pending)])
            self._keys, inv = np.unique(keys, return_inverse=True)
            self._counts = np.bincount(inv, weights=counts, minlength=self._keys.size).astype(np.int64)
            self._pending, self._n_pending = [], 0

    @property
    def keys(self) -> np.ndarray:
        """The occupied keys, sorted."""
        self._flush()
        return self._keys

    @property
    def counts(self) -> np.ndarray:
        """The count of each key."""
        self._flush()
        return self._counts


class QuantileSketch(_Histogram):
    """Quantiles of a stream of floats, accurate relative to their distance from ``center``.

    Values are binned as ``v - center``, so a quantile ``q`` comes back within
    ``rel_acc * |q - center|`` of the exact value of that rank (rank
    floor(p (n - 1)), numpy's ``method="lower"``), and the median distance from a
    point ``x`` within ``rel_acc * (that distance + |x - center|)``. With the center
    near the data (a first block's mean, say) dispersion statistics are therefore
    accurate relative to themselves, however small the spread is against the
    values. Values with ``|v - center| < min_abs`` count as the center itself.
    """

    def __init__(self, rel_acc: float = 1e-4, min_abs: float = float(np.finfo(np.float64).tiny),
                 center: float = 0.0):
        self.rel_acc = rel_acc
        self.center = float(center)
        self.gamma = (1 + rel_acc) / (1 - rel_acc)
        self._log_gamma = math.log(self.gamma)
        self.min_abs = min_abs
        self._init_counts()  # keys are signed: sign(v) * (key offset)
        self.zeros = 0

    # Positive keys start at 1, negative at -1; the offset keeps log keys positive.
    _OFFSET = 1 << 40

    def _encode(self, v: np.ndarray) -> np.ndarray:
        k = np.ceil(np.log(np.abs(v)) / self._log_gamma).astype(np.int64) + self._OFFSET
        return np.where(v > 0, k, -k)

    def _decode(self, keys: np.ndarray) -> np.ndarray:
        k = np.abs(keys) - self._OFFSET
        mag = 2.0 * np.exp(k * self._log_gamma) / (self.gamma + 1.0)
        return np.where(keys > 0, mag, -mag)

    def add(self, values: np.ndarray) -> None:
        v = np.asarray(values, dtype=np.float64).ravel()
        v = v[np.isfinite(v)] - self.center
        small = np.abs(v) < self.min_abs
        self.zeros += int(small.sum())
        keys, counts = np.unique(self._encode(v[~small]), return_counts=True)
        self._add_counts(keys, counts)

    def merge(self, other: "QuantileSketch") -> None:
        if (other.rel_acc, other.min_abs, other.center) != (self.rel_acc, self.min_abs, self.center):
            raise ValueError("can only merge sketches of the same accuracy and center")
        self.zeros += other.zeros
        self._merge_histogram(other)

    @property
    def count(self) -> int:
        return int(self.counts.sum()) + self.zeros

    def _offset_bins(self) -> Tuple[np.ndarray, np.ndarray]:
        """Representative values minus the center (sorted ascending) and their counts."""
        vals = np.append(self._decode(self.keys), 0.0) if self.zeros else self._decode(self.keys)
        cnts = np.append(self.counts, self.zeros) if self.zeros else self.counts
        order = np.argsort(vals, kind="stable")
        return vals[order], cnts[order]

    def bins(self) -> Tuple[np.ndarray, np.ndarray]:
        """Representative values (sorted ascending) and their counts."""
        vals, cnts = self._offset_bins()
        return self.center + vals, cnts

    def quantile(self, q) -> np.ndarray:
        """Quantiles at ``q`` in [0, 1] (lower-rank convention), NaN if empty."""
        q = np.atleast_1d(np.asarray(q, dtype=np.float64))
        if self.count == 0:
            return np.full(q.shape, np.nan)
        vals, cnts = self._offset_bins()
        cum = np.cumsum(cnts)
        rank = np.floor(q * (self.count - 1))
        return self.center + vals[np.searchsorted(cum, rank, side="right")]

    def median_abs_deviation_from(self, center: float) -> float:
        """Median of |v - center| (lower median): the radius about ``center`` holding
        half the values, to ``rel_acc * (radius + |center - self.center|)``."""
        if self.count == 0:
            return math.nan
        vals, cnts = self._offset_bins()
        dev = np.abs(vals - (center - self.center))
        order = np.argsort(dev, kind="stable")
        cum = np.cumsum(cnts[order])
        return float(dev[order][np.searchsorted(cum, 0.5 * (self.count - 1), side="right")])


class PointSketch(_Histogram):
    """Distances of a stream of 2-D points from a point chosen at the end (the MPI),
    from integer counts in log-polar cells about ``center``: mergeable like
    :class:`QuantileSketch`, and independent of chunking and order.

    A point u = p - center is represented by the cell's radius (within ``rel_acc``
    |u|) and the cell's middle angle (within pi / n_angles). About a point x with
    d = x - center, every represented distance is within
    ``rel_acc (r + |d|) + (2 pi / n_angles) |d|`` of the true one (the radial part
    moves it by at most rel_acc |u|; turning u by an angle a about the center moves
    |u - d| by at most min(|u| a, |u| |d| a / |u - d|), hence by at most |d| times
    the cell width), so quantiles and the mean of the distances are within that bound
    of the exact ones for their value r. With the center near the MPI (block 0's)
    |d| is a small fraction of the spread.
    """

    _OFFSET = 1 << 40

    def __init__(self, rel_acc: float = 1e-3, n_angles: int = 128, center: Tuple[float, float] = (0.0, 0.0)):
        self.rel_acc, self.n_angles = rel_acc, n_angles
        self.center = (float(center[0]), float(center[1]))
        self._log_gamma = math.log((1 + rel_acc) / (1 - rel_acc))
        self._init_counts()
        self.zeros = 0

    def add(self, points: np.ndarray) -> None:
        p = np.asarray(points, dtype=np.float64).reshape(-1, 2)
        p = p[np.isfinite(p).all(axis=1)]
        u, v = p[:, 0] - self.center[0], p[:, 1] - self.center[1]
        rho = np.hypot(u, v)
        small = rho < float(np.finfo(np.float64).tiny)
        self.zeros += int(small.sum())
        rho, u, v = rho[~small], u[~small], v[~small]
        k_r = np.ceil(np.log(rho) / self._log_gamma).astype(np.int64) + self._OFFSET
        k_a = np.floor((np.arctan2(v, u) + math.pi) / (2 * math.pi) * self.n_angles).astype(np.int64)
        keys, counts = np.unique(k_r * self.n_angles + np.minimum(k_a, self.n_angles - 1), return_counts=True)
        self._add_counts(keys, counts)

    def merge(self, other: "PointSketch") -> None:
        if (other.rel_acc, other.n_angles, other.center) != (self.rel_acc, self.n_angles, self.center):
            raise ValueError("can only merge point sketches of the same accuracy and center")
        self.zeros += other.zeros
        self._merge_histogram(other)

    @property
    def count(self) -> int:
        return int(self.counts.sum()) + self.zeros

    def error_bound(self, r: float, point: Tuple[float, float]) -> float:
        """The bound above on a distance statistic of value ``r`` about ``point`` (m)."""
        d = math.hypot(point[0] - self.center[0], point[1] - self.center[1])
        return self.rel_acc * (r + d) + 2 * math.pi / self.n_angles * d

    def _distances(self, point: Tuple[float, float]) -> Tuple[np.ndarray, np.ndarray]:
        """Represented distances from ``point`` (sorted) and their counts."""
        k_r, k_a = np.divmod(self.keys, self.n_angles)
        rho = 2.0 * np.exp((k_r - self._OFFSET) * self._log_gamma) / (1 + math.exp(self._log_gamma))
        phi = (k_a + 0.5) / self.n_angles * 2 * math.pi - math.pi
        dx, dy = point[0] - self.center[0], point[1] - self.center[1]
        dist = np.hypot(rho * np.cos(phi) - dx, rho * np.sin(phi) - dy)
        cnts = self.counts
        if self.zeros:
            dist, cnts = np.append(dist, math.hypot(dx, dy)), np.append(cnts, self.zeros)
        order = np.argsort(dist, kind="stable")
        return dist[order], cnts[order]

    def radius_quantile(self, point: Tuple[float, float], q: float) -> float:
        """The radius about ``point`` holding the fraction ``q`` of the points
        (lower-rank convention, rank floor(q (n - 1))); NaN if empty."""
        if self.count == 0:
            return math.nan
        dist, cnts = self._distances(point)
        return float(dist[np.searchsorted(np.cumsum(cnts), math.floor(q * (self.count - 1)), side="right")])

    def mean_radius(self, point: Tuple[float, float]) -> float:
        """Mean distance of the points from ``point``; NaN if empty."""
        if self.count == 0:
            return math.nan
        dist, cnts = self._distances(point)
        return float((dist * cnts).sum() / cnts.sum())
