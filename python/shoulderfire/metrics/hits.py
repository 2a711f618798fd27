"""Hits per burst when some errors are shared by every shot of the burst.

Given a burst's motion, shot k lands normally about its mean point m_k (h, v in m) with
its own scatter (sd s_h, s_v: dispersion, muzzle velocity; independent per shot), plus a
shift S = (S_h, S_v) shared by all the burst's shots (aim and wind errors; normal, sd
sigma_h, sigma_v). Given S the shots are independent, each hitting with an exact normal
probability p_k(S) (:func:`~shoulderfire.metrics.shot_probability.shot_probability`). So

    first-round P(hit) = E[p_1(S)],   expected hits = sum_k E[p_k(S)]

in closed form (the shift only widens each shot's normal), while

    P(k hits) = E[ Poisson-binomial(k; p_1(S), ..., p_K(S)) ],  P(>= 1) = 1 - P(0 hits)

need the expectation over S: a tensor product of one rule per axis. Multiplying the
marginal probabilities, 1 - prod(1 - E[p_k]), treats shared errors as independent and
overstates P(>= 1 hit) (tests/metrics/test_hits.py shows by how much).

The rule per axis depends on the ratio r = sigma / s of the shared to the per-shot sd:

- r <= 2: Gauss-Hermite with n = max(8, ceil(4 + 4 r + 4 r^2)) nodes (the integrand is
  smooth on the shift's scale): 8 at r = 0.5, 12 at r = 1, 19 at r = 1.5, 28 at r = 2.
  Against the exact two-shot P(>= 1 hit) on a rectangle (the shift's axes factorise it
  into 1-D integrals, tests/metrics/test_hits.py) the error is at most 3e-8, 2.5e-6, 8e-6
  and 2e-5 there (an earlier 1-D check had claimed 4e-9 to 1e-6: the tensor product in two
  axes is worse). Twice the nodes would bring all four under 2e-8 at four times this
  part's cost;
- r > 2 (and s = 0, shots certain given the shift): composite Gauss-Legendre, 6 nodes a
  panel, on panels that end where some shot's probability changes fastest (the target's
  edges minus the shot's mean, +-1, 3 and 6 s) and at most 0.5 sigma wide, over +-8 sigma.
  Every panel holds a smooth piece, so the rule stays accurate however small s is (1e-11
  on the same check).

On both axes' Gauss-Hermite rules the core leaves the tensor product's lightest node pairs
out, up to PAIR_BUDGET (1e-9) of weight: each pair adds a probability times its weight, so
that weight bounds the change in every P(k hits), and each burst states it
(``BurstHits.skipped_weight``). A 13 x 12 rule drops 20 of its 156 pairs, a 28 x 28 one 440
of 784.

An ellipse's per-shot probability is itself a quadrature, too costly at the composite
rule's node count: ellipses keep Gauss-Hermite, with at most 64 nodes per axis, whose
error grows past r = 2 (about 1e-3 at r = 4, 1e-2 at r = 10); a warning says so, and
rectangles and silhouettes have no such limit. The composite rule costs far more nodes
(hundreds per axis) than Gauss-Hermite: a population whose shared errors dwarf the
per-shot scatter takes correspondingly longer.
"""
from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, NamedTuple, Tuple

import numpy as np

from ..models.ballistics import FlightTable, error_spreads, row_tables
from ..util.errors import InputError
from .shot_probability import shot_probability, unfired_away

if TYPE_CHECKING:  # pragma: no cover
    from ..inputs.flight import Engagement
    from ..inputs.target import Target

#: Above this shared-to-shot sd ratio an axis takes the composite rule.
GH_MAX_RATIO = 2.0
#: Most Gauss-Hermite nodes per axis (ellipses at large ratios).
_GH_MAX_NODES = 64
#: Panels of the composite rule span +-_SPAN shared sds, each at most _PANEL wide.
_SPAN, _PANEL, _GL = 8.0, 0.5, 6
#: Elements of the (rows, shots, nodes_h, nodes_v) work arrays held at once.
_WORK = 4_000_000
#: The most weight the hit kernel may leave out of a burst's sum over node pairs of a
#: Gauss-Hermite tensor rule (a bound on the change in every P(k hits)): the lightest
#: pairs up to this sum, 20 of a 13 x 12 rule's 156 pairs, 440 of a 28 x 28 one's 784;
#: under every rule's own stated error (3e-8 and up).
PAIR_BUDGET = 1e-9


@dataclass(frozen=True)
class BurstHits:
    """Hit statistics per burst (arrays over the N bursts).

    Attributes
    ----------
    per_shot : ndarray (N, K)
        Each shot's hit probability, the shared errors integrated (exact).
    first : ndarray (N,)
        First-round hit probability (``per_shot[:, 0]``).
    expected : ndarray (N,)
        Expected hits per burst (the sum of ``per_shot``).
    any : ndarray (N,)
        P(at least one hit), integrated over the shared errors.
    distribution : ndarray (N, K + 1)
        P(exactly k hits), k = 0..K.
    skipped_weight : ndarray (N,)
        The summed weight of the shift's node pairs left out of each burst's sum (a
        Gauss-Hermite tensor's corners, at most :data:`PAIR_BUDGET`; for the composite
        rule a bound, its pairs times the core's 1e-16 cut): a bound on what they change in
        each of ``distribution`` and ``any``, on top of the rule's own error.
    """

    per_shot: np.ndarray
    first: np.ndarray
    expected: np.ndarray
    any: np.ndarray
    distribution: np.ndarray
    skipped_weight: np.ndarray


def _rule_gh(ratio: float) -> Tuple[np.ndarray, np.ndarray]:
    r = min(ratio, 1e3)
    return _gauss_hermite(min(max(8, int(math.ceil(4 + 4 * r + 4 * r * r))), _GH_MAX_NODES))


@functools.lru_cache(maxsize=None)
def _gauss_hermite(n: int) -> Tuple[np.ndarray, np.ndarray]:
    """The n-node Gauss-Hermite rule of the standard normal (nodes, weights summing to 1),
    read-only: a range card asks for the same few rules at every range and chunk."""
    z, w = np.polynomial.hermite_e.hermegauss(n)
    w = w / w.sum()
    z.setflags(write=False)
    w.setflags(write=False)
    return z, w


def _rule_panels(edges: np.ndarray, s_over_sigma: np.ndarray) -> Tuple[np.ndarray, np.ndarray]:
    """Composite Gauss-Legendre nodes and weights (N, n) of the standard normal shift,
    for shifts z whose integrand changes fast near each z = edge (N, E, in shared sds),
    on the scale s_over_sigma (N,)."""
    n_rows = edges.shape[0]
    n_base = int(2 * _SPAN / _PANEL) + 1
    base = np.broadcast_to(np.linspace(-_SPAN, _SPAN, n_base), (n_rows, n_base))
    offsets = np.array([-6.0, -3.0, -1.0, 0.0, 1.0, 3.0, 6.0])
    near = (edges[:, :, None] + offsets * s_over_sigma[:, None, None]).reshape(n_rows, -1)
    pts = np.sort(np.concatenate([base, np.clip(near, -_SPAN, _SPAN)], axis=1), axis=1)
    t, w = np.polynomial.legendre.leggauss(_GL)
    left, half = pts[:, :-1, None], 0.5 * np.diff(pts, axis=1)[:, :, None]
    z = (left + half * (t + 1.0)).reshape(n_rows, -1)
    weights = (half * w).reshape(n_rows, -1) * np.exp(-0.5 * z * z) / math.sqrt(2 * math.pi)
    return z, weights


def _axis_edges(target: "Target", axis: int) -> np.ndarray:
    """The target's edge coordinates along ``axis`` (0 = h, 1 = v), in m from the aim point."""
    rects = target.rectangles()
    return np.unique(rects[:, 2 * axis:2 * axis + 2].ravel())


class _Rule(NamedTuple):
    """One axis's shift rule: nodes (N, n) in m, weights (N, n), and whether the weights
    are one rule's in every row (Gauss-Hermite, scaled per row: its pairs may be cut)."""

    z: np.ndarray
    w: np.ndarray
    gauss_hermite: bool


def _nodes(target: "Target", axis: int, means: np.ndarray, shot_sd: np.ndarray,
           shared_sd: np.ndarray) -> _Rule:
    """The shift's rule along ``axis`` for bursts whose shots' means are ``means`` (N, K)
    on that axis."""
    n_rows = means.shape[0]
    if np.all(shared_sd == 0.0):
        return _Rule(np.zeros((n_rows, 1)), np.ones((n_rows, 1)), False)
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.where(shot_sd > 0, shared_sd / shot_sd, np.inf)
    worst = float(np.max(ratio))
    if worst <= GH_MAX_RATIO or target.shape == "ellipse":
        if worst > GH_MAX_RATIO:
            import warnings

            warnings.warn(f"an ellipse target with shared errors {min(worst, 1e9):.3g} x the per-shot scatter: "
                          "P(>= 1 hit) and the hits' distribution carry a quadrature error up to ~1e-2 at 10x; "
                          "a rectangle or silhouette target has none", RuntimeWarning, stacklevel=4)
        z, w = _rule_gh(worst)
        return _Rule(shared_sd[:, None] * z, np.broadcast_to(w, (n_rows, len(w))), True)
    edges = _axis_edges(target, axis)
    safe = np.where(shared_sd > 0, shared_sd, 1.0)
    rel = (edges[None, None, :] - means[:, :, None]).reshape(n_rows, -1) / safe[:, None]
    z, w = _rule_panels(rel, shot_sd / safe)
    return _Rule(np.where(shared_sd[:, None] > 0, shared_sd[:, None] * z, 0.0),
                 np.where(shared_sd[:, None] > 0, w, 1.0 / w.shape[1]), False)


def burst_hits(points: Any, shot_sd: Any, shared_sd: Any, target: "Target") -> BurstHits:
    """Hit statistics of N bursts on ``target``.

    Parameters
    ----------
    points : array (N, K, 2)
        Each shot's mean impact point (h right, v up; m from the point of aim).
    shot_sd : array (2,) or (N, 2)
        Each shot's own sd per axis (h, v) on the target face (m): independent per shot.
    shared_sd : array (2,) or (N, 2)
        The sd per axis of the shift shared by a burst's shots (m).
    target : Target
        Its ``dispersion_mrad`` is not used: the sds here already hold every error.

    Returns
    -------
    BurstHits
    """
    p = np.asarray(points, dtype=np.float64)
    if p.ndim != 3 or p.shape[2] != 2:
        raise InputError(f"impact points need shape (N, rounds, 2), got {p.shape}")
    n, k = p.shape[:2]
    s = np.broadcast_to(np.asarray(shot_sd, np.float64), (n, 2))
    g = np.broadcast_to(np.asarray(shared_sd, np.float64), (n, 2))
    if not (np.all(np.isfinite(s)) and np.all(s >= 0) and np.all(np.isfinite(g)) and np.all(g >= 0)):
        raise InputError("`shot_sd` and `shared_sd` must be finite and >= 0 (m)")
    total = np.hypot(s, g)
    per_shot = shot_probability(target, p, total[:, None, 0], total[:, None, 1])
    dist, skipped = np.empty((n, k + 1)), np.zeros(n)
    if n:
        # Rows per piece: the work arrays (rows, K, nodes_h, nodes_v) of an ellipse, and
        # the node arrays of the composite rule, stay bounded.
        nh = _nodes(target, 0, p[:1, :, 0], s[:1, 0], g[:1, 0])[0].shape[1]
        nv = _nodes(target, 1, p[:1, :, 1], s[:1, 1], g[:1, 1])[0].shape[1]
        per_row = (k + 1) * nh * nv if target.shape == "ellipse" else 8 * (nh + nv)
        step = max(1, _WORK // max(1, per_row))
        for a in range(0, n, step):
            b = min(n, a + step)
            dist[a:b], skipped[a:b] = _distribution(p[a:b], s[a:b], g[a:b], target)
    return BurstHits(per_shot=per_shot, first=per_shot[:, 0], expected=per_shot.sum(axis=1), any=1.0 - dist[:, 0],
                     distribution=dist, skipped_weight=skipped)


def _pair_cut(h: _Rule, v: _Rule) -> Tuple[float, np.ndarray]:
    """The kernel's cut for the rules ``h``, ``v``, and the weight it leaves out of each
    row's sum (N,). For Gauss-Hermite on both axes (one rule in every row), the lightest
    pairs up to :data:`PAIR_BUDGET`; else the default cut, bounded by pairs x cut (the
    composite rule keeps its stated 1e-10: its many light pairs would sum past that)."""
    from .. import _core

    n = h.w.shape[0]
    if n == 0 or not (h.gauss_hermite and v.gauss_hermite):
        cut = _core.NEGLIGIBLE_PAIR_WEIGHT
        return cut, np.full(n, cut * h.w.shape[1] * v.w.shape[1])
    pairs = np.sort(np.multiply.outer(h.w[0], v.w[0]).ravel())
    light = int(np.searchsorted(np.cumsum(pairs), PAIR_BUDGET, side="right"))
    cut = float(pairs[light]) if light < len(pairs) else 1.0
    return cut, np.full(n, pairs[pairs < cut].sum())


def _distribution(p: np.ndarray, s: np.ndarray, g: np.ndarray, target: "Target") -> Tuple[np.ndarray, np.ndarray]:
    """P(k hits) (N, K + 1): the Poisson-binomial given the shift, averaged over the
    nodes (the core's loop for rectangles and silhouettes, numpy for an ellipse), and the
    weight left out of each row's sum (N,)."""
    rule_h, rule_v = _nodes(target, 0, p[:, :, 0], s[:, 0], g[:, 0]), _nodes(target, 1, p[:, :, 1], s[:, 1], g[:, 1])
    (zh, wh, _), (zv, wv, _) = rule_h, rule_v
    n, k = p.shape[:2]
    if target.shape != "ellipse":
        from .. import _core

        def c(x: np.ndarray) -> np.ndarray:  # every row's own copy, contiguous, as the core reads it
            return np.ascontiguousarray(np.broadcast_to(x, (n, x.shape[-1])) if x.ndim == 2 else x)

        cut, skipped = _pair_cut(rule_h, rule_v)
        return _core.hit_distribution(c(p), c(s), c(zh), c(wh), c(zv), c(wv), np.ascontiguousarray(target.rectangles()),
                                      cut), skipped
    pts = np.stack(np.broadcast_arrays(p[:, :, None, None, 0] + zh[:, None, :, None],
                                       p[:, :, None, None, 1] + zv[:, None, None, :]), axis=-1)
    prob = shot_probability(target, pts, s[:, None, None, None, 0], s[:, None, None, None, 1])  # (N, K, nh, nv)
    dist = np.zeros((n, zh.shape[1], zv.shape[1], k + 1))
    dist[..., 0] = 1.0
    for j in range(k):  # add shot j: P_new(c) = P(c) (1 - p) + P(c - 1) p
        q = prob[:, j, :, :, None]
        dist[..., 1:] = dist[..., 1:] * (1.0 - q) + dist[..., :-1] * q
        dist[..., 0] *= 1.0 - prob[:, j]
    w = wh[:, :, None] * wv[:, None, :]
    return np.einsum("nij,nijk->nk", w, dist), np.zeros(n)


class AtRange(NamedTuple):
    """What :func:`at_range` gives: a :class:`BurstHits` per range, the mean impact
    points (ranges, N, K, 2) in m (NaN for a round not fired), the rows' flight table (fields (N, ranges)), and the
    sds (N, ranges, 2) in m (h, v) of the shift a burst's shots share and of each shot's
    own scatter."""

    hits: list
    points: np.ndarray
    rows: "FlightTable"
    shared_sd: np.ndarray
    shot_sd: np.ndarray


def at_range(engagement: "Engagement", v_angles: Any, h_angles: Any, muzzle_velocity: Any,
             ranges: Any, solved: Any = None) -> AtRange:
    """Hit statistics of N bursts at each of ``ranges`` (m): shots leaving at
    ``v_angles``, ``h_angles`` (N, K) (rad, from the zeroed bore) with the rows' muzzle
    velocities (N,) (m/s). With ``solved`` (N,), the NaN rounds of a solved row (not fired:
    its operating group short-stroked) count as misses."""
    va, ha = np.asarray(v_angles, np.float64), np.asarray(h_angles, np.float64)
    rows = row_tables(engagement.flight, ranges, np.broadcast_to(muzzle_velocity, va.shape[:1]))
    # (ranges, N, K, 2): NaN for a round not fired. Sights set for the range and the mean
    # wind put the nominal shot on the aim.
    points = rows.impacts(va, ha, range_major=True, from_nominal=engagement.sights == "range")
    # The hits count a solved row's unfired rounds as misses; the points stay as fired (NaN
    # for the others), for the group statistics over the rounds fired.
    aimed = points if solved is None else \
        unfired_away(points.reshape(-1, *points.shape[2:]), np.tile(solved, len(points))).reshape(points.shape)
    shared, shot = error_spreads(engagement.budget, rows, engagement.target.dispersion_mrad)  # (N, ranges, 2)
    hits = [burst_hits(aimed[j], shot[:, j], shared[:, j], engagement.target) for j in range(points.shape[0])]
    return AtRange(hits, points, rows, shared, shot)
