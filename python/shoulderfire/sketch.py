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


class QuantileSketch:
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
        self.keys = np.empty(0, dtype=np.int64)  # signed: sign(v) * (key offset)
        self.counts = np.empty(0, dtype=np.int64)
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
        self._merge_counts(keys, counts)

    def merge(self, other: "QuantileSketch") -> None:
        if (other.rel_acc, other.min_abs, other.center) != (self.rel_acc, self.min_abs, self.center):
            raise ValueError("can only merge sketches of the same accuracy and center")
        self.zeros += other.zeros
        self._merge_counts(other.keys, other.counts)

    def _merge_counts(self, keys: np.ndarray, counts: np.ndarray) -> None:
        all_keys = np.concatenate([self.keys, keys])
        all_counts = np.concatenate([self.counts, counts])
        self.keys, inv = np.unique(all_keys, return_inverse=True)
        self.counts = np.bincount(inv, weights=all_counts, minlength=self.keys.size).astype(np.int64)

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
