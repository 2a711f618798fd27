"""Hits per burst with shared aim and wind errors: the quadrature against brute-force
Monte Carlo of the same model (sampled shared shifts and per-shot scatter, a hit counted
by the target's own outline), within 4 standard errors at 4x10^5 bursts."""
import math

import numpy as np
import pytest

import shoulderfire as sf
from shoulderfire.inputs.flight import Engagement, ErrorBudget, Flight
from shoulderfire.metrics.hits import at_range, burst_hits
from shoulderfire.metrics.shot_probability import shot_probability

N_MC = 400_000


def _brute(points, shot_sd, shared_sd, target, rng, n=N_MC):
    """P(k hits) of one burst: every burst draws its shift, every shot its scatter."""
    k = points.shape[0]
    counts = np.zeros(k + 1)
    for a in range(0, n, 100_000):
        m = min(100_000, n - a)
        x = points[None] + rng.normal(size=(m, 1, 2)) * shared_sd + rng.normal(size=(m, k, 2)) * shot_sd
        hits = shot_probability(target, x, 0.0, 0.0).sum(axis=1).astype(int)
        counts += np.bincount(hits, minlength=k + 1)
    return counts / n


def _assert_within_4_se(got, ref, n=N_MC):
    se = np.sqrt(np.maximum(ref * (1 - ref), 1.0 / n) / n)
    assert np.all(np.abs(got - ref) <= 4 * se + 1e-9), (got, ref, (got - ref) / se)


TARGETS = {"rectangle": sf.Target(width=0.5, height=1.0), "standing": sf.Target.named("standing"),
           "kneeling": sf.Target.named("kneeling", center_v=0.1), "ellipse": sf.Target(width=0.6, height=0.9,
                                                                                      shape="ellipse")}
SPREADS = {  # (shot sd, shared sd) per axis, m: every regime of the rule
    "comparable": ((0.30, 0.35), (0.30, 0.25)),
    "shot-dominated": ((0.30, 0.30), (0.05, 0.08)),
    "shared-dominated": ((0.04, 0.05), (0.40, 0.30)),
    "certain shots": ((0.0, 0.0), (0.30, 0.30)),
    "one axis shared only": ((0.2, 0.2), (0.0, 0.4)),
}


@pytest.mark.parametrize("spread", list(SPREADS))
@pytest.mark.parametrize("name", list(TARGETS))
def test_hit_distribution_matches_brute_force_monte_carlo(name, spread):
    target = TARGETS[name]
    if name == "ellipse" and spread in ("shared-dominated", "certain shots"):
        pytest.skip("ellipses keep Gauss-Hermite: their error past a ratio of 2 is documented and warned of")
    shot, shared = (np.array(v) for v in SPREADS[spread])
    # A stable seed (str hash() changes every run, so a failure could not be replayed).
    import zlib

    rng = np.random.default_rng(zlib.crc32(f"{name}|{spread}".encode()))
    pts = np.stack([np.linspace(-0.1, 0.35, 5), np.linspace(0.0, 0.9, 5)], axis=-1)  # a climbing, drifting burst
    got = burst_hits(pts[None], shot, shared, target)
    ref = _brute(pts, shot, shared, target, rng)
    _assert_within_4_se(got.distribution[0], ref)
    assert got.any[0] == pytest.approx(1.0 - got.distribution[0, 0])
    # The expected hits and the first round need no quadrature: compare with the counts' mean.
    assert got.expected[0] == pytest.approx((ref * np.arange(6)).sum(), abs=4 * 2.0 / math.sqrt(N_MC))
    assert got.distribution[0].sum() == pytest.approx(1.0, abs=1e-9)


def test_the_independence_shortcut_is_measurably_wrong_with_aim_error():
    # A large shared aim error: multiplying the per-shot probabilities as if the shots
    # were independent overstates P(>= 1 hit) by far more than the Monte Carlo's error.
    target = sf.Target.named("standing")
    shot, shared = np.array([0.1, 0.1]), np.array([0.5, 0.5])
    pts = np.zeros((5, 2))
    got = burst_hits(pts[None], shot, shared, target)
    ref = _brute(pts, shot, shared, target, np.random.default_rng(3))
    independent = 1.0 - np.prod(1.0 - got.per_shot[0])
    se = math.sqrt(ref[0] * (1 - ref[0]) / N_MC)
    assert abs(got.any[0] - (1 - ref[0])) < 4 * se
    assert independent - (1 - ref[0]) > 50 * se  # the shortcut is off by > 50 standard errors


def test_hits_at_range_match_a_brute_force_burst_through_the_flight():
    # The whole chain: a shooter's burst, the flight table, the budget's errors (aim and
    # wind per burst, dispersion and muzzle velocity per shot), sampled and flown shot by
    # shot in the table's own form, against the integrated card.
    res = sf.simulate(burst=sf.Burst(rounds=4))
    budget = ErrorBudget(aim_sd_mrad=0.8, wind_sd=1.5, muzzle_velocity_sd=8.0)
    eng = Engagement(target=sf.Target.named("standing", dispersion_mrad=0.6), flight=Flight(crosswind=2.0),
                     budget=budget)
    rng = np.random.default_rng(11)
    for r in (200.0, 450.0):
        hits = at_range(eng, res.launch_angles[None], res.launch_angles_h[None], [915.0], [r]).hits
        table = eng.flight.table([r], 915.0)
        n, k = N_MC, 4
        aim = rng.normal(size=(n, 1, 2)) * 1e-3 * budget.aim_sd_mrad
        disp = rng.normal(size=(n, k, 2)) * 1e-3 * 0.6
        wind = rng.normal(size=(n, 1)) * budget.wind_sd
        dv0 = rng.normal(size=(n, k)) * budget.muzzle_velocity_sd
        # Angles add in tangent (small angles); the table's form carries the rest.
        x = table.impacts(res.launch_angles[None] + aim[..., 1] + disp[..., 1],
                          res.launch_angles_h[None] + aim[..., 0] + disp[..., 0], dv0, wind)[:, :, 0, :]
        counts = np.bincount(shot_probability(eng.target, x, 0.0, 0.0).sum(axis=1).astype(int), minlength=k + 1) / n
        # The card neglects the h-v correlation of v0 scatter in a crosswind and adds
        # angles in tangent space: both far below the Monte Carlo's error here.
        _assert_within_4_se(hits[0].distribution[0], counts)


def test_bad_hit_inputs_are_named():
    t = sf.Target(width=0.5, height=1.0)
    with pytest.raises(sf.InputError, match="shape"):
        burst_hits(np.zeros((5, 2)), [0.1, 0.1], [0.1, 0.1], t)
    with pytest.raises(sf.InputError, match="shot_sd"):
        burst_hits(np.zeros((1, 5, 2)), [-0.1, 0.1], [0.1, 0.1], t)
    with pytest.raises(sf.InputError, match="parts"):
        sf.Target(shape="silhouette", parts=((0, 1, 0, 1), (0.5, 1.5, 0.5, 1.5)))  # overlapping


# The stated accuracy of P(>= 1 hit) (metrics/hits.py's docstring), per ratio r of the
# shared to the per-shot sd: Gauss-Hermite up to r = 2, the composite rule past it.
STATED = {0.5: 3e-8, 1.0: 2.5e-6, 1.5: 8e-6, 2.0: 2e-5, 3.0: 1e-10, 6.0: 1e-10}


@pytest.mark.parametrize("ratio", sorted(STATED))
def test_p_any_meets_its_stated_accuracy_against_an_exact_two_shot_reference(ratio):
    """Two shots on a rectangle with a shared normal shift: P(both hit) = E_h[A1 A2] E_v[B1 B2]
    (the shift's axes are independent and each shot's probability is a product over the
    axes), so P(>= 1) = p1 + p2 - P(both) is exact from 1-D integrals (scipy's quad)."""
    from scipy.integrate import quad
    from scipy.stats import norm

    from shoulderfire.inputs.target import Target

    target = Target(width=0.5, height=1.0)
    s = 0.1
    g = ratio * s
    worst = 0.0
    for pts in (np.array([[0.0, 0.0], [0.1, 0.3]]), np.array([[0.2, 0.4], [0.3, 0.6]]),
                np.array([[-0.1, -0.45], [0.05, 0.5]])):
        got = burst_hits(pts[None], [s, s], [g, g], target)

        def axis(k, x, j, half, pts=pts):
            return norm.cdf((half - pts[k, j] - x) / s) - norm.cdf((-half - pts[k, j] - x) / s)

        def mean(f):
            return quad(lambda x: f(x) * norm.pdf(x, 0.0, g), -12 * g, 12 * g, epsabs=1e-14, epsrel=1e-13,
                        limit=400)[0]

        both = mean(lambda x: axis(0, x, 0, 0.25) * axis(1, x, 0, 0.25)) * \
            mean(lambda y: axis(0, y, 1, 0.5) * axis(1, y, 1, 0.5))
        single = [mean(lambda x, k=k: axis(k, x, 0, 0.25)) * mean(lambda y, k=k: axis(k, y, 1, 0.5)) for k in (0, 1)]
        assert got.first[0] == pytest.approx(single[0], abs=1e-14)  # the marginal: closed form
        assert got.expected[0] == pytest.approx(sum(single), abs=1e-14)
        worst = max(worst, abs(got.any[0] - (single[0] + single[1] - both)))
    assert worst <= STATED[ratio], worst


def test_the_kernels_normal_cdf_keeps_the_far_tails_digits():
    # One shot, no shared shift, a band unbounded but for one v edge: the core's P(hit) is
    # Phi(edge / sd) itself (its vectorised erfc, issue 38), against scipy's ndtr (cephes),
    # relative, so that the tails' digits count: a miss far off the target must not read
    # as certain, nor a sure hit as a miss.
    from scipy.special import ndtr

    from shoulderfire import _core

    x = np.linspace(-8.4, 8.4, 4001)
    n = x.size
    means = np.zeros((n, 1, 2))
    shot_sd = np.column_stack([np.ones(n), np.full(n, 0.7)])
    one = np.ones((n, 1))
    rects = np.array([[-1e3, 1e3, -1e3, 0.0]])
    means[:, 0, 1] = -0.7 * x  # the shot's centre below the edge at 0 by x sds
    dist = _core.hit_distribution(means, shot_sd, 0 * one, one, 0 * one, one, rects)
    # (The rounding of x / sqrt 2 alone moves Phi by about x^2 1e-16 relative: 7e-15 at 8.)
    np.testing.assert_allclose(dist[:, 1], ndtr(x), rtol=3e-14, atol=0)
    np.testing.assert_allclose(dist[:, 0] + dist[:, 1], 1.0, rtol=0, atol=1e-15)


@pytest.mark.parametrize("ratio", [1.0, 1.5, 2.0])
def test_the_pairs_left_out_change_no_probability_by_more_than_their_stated_weight(ratio):
    """The kernel leaves the tensor rule's lightest node pairs out, up to PAIR_BUDGET of
    weight: against the sum over every pair (the same kernel, no cut), each P(k hits)
    moves by at most `skipped_weight`, which is the weight of the pairs left out (the
    distribution sums to 1 less it) and within the budget."""
    from shoulderfire import _core
    from shoulderfire.metrics import hits

    target = sf.Target.named("standing")
    rng = np.random.default_rng(5)
    pts = np.stack([rng.uniform(-0.2, 0.2, (40, 5)), rng.uniform(-0.3, 0.9, (40, 5))], axis=-1)
    shot = np.array([0.12, 0.15])
    got = burst_hits(pts, shot, ratio * shot, target)
    rule_h = hits._nodes(target, 0, pts[:, :, 0], np.full(40, shot[0]), np.full(40, ratio * shot[0]))
    rule_v = hits._nodes(target, 1, pts[:, :, 1], np.full(40, shot[1]), np.full(40, ratio * shot[1]))
    assert rule_h.gauss_hermite and rule_v.gauss_hermite

    def rows(x):
        return np.ascontiguousarray(np.broadcast_to(x, (40, x.shape[-1])))

    every_pair = _core.hit_distribution(np.ascontiguousarray(pts), rows(shot[None]), rows(rule_h.z), rows(rule_h.w),
                                        rows(rule_v.z), rows(rule_v.w), target.rectangles(), 0.0)
    assert 0 < got.skipped_weight[0] <= hits.PAIR_BUDGET
    assert np.all(np.abs(got.distribution - every_pair) <= got.skipped_weight[:, None] + 1e-15)
    np.testing.assert_allclose(got.distribution.sum(axis=1), 1.0 - got.skipped_weight, atol=1e-13)
    np.testing.assert_allclose(every_pair.sum(axis=1), 1.0, atol=1e-13)


def test_the_composite_rule_and_an_ellipse_leave_out_only_what_they_state():
    pts = np.array([[[0.0, 0.1], [0.05, 0.4]]])
    wide = burst_hits(pts, [0.02, 0.02], [0.3, 0.3], sf.Target.named("standing"))  # the composite rule
    assert 0 <= wide.skipped_weight[0] < 1e-9
    np.testing.assert_allclose(wide.distribution.sum(), 1.0, atol=1e-12)
    ellipse = burst_hits(pts, [0.1, 0.1], [0.1, 0.1], TARGETS["ellipse"])  # numpy, every pair
    assert ellipse.skipped_weight[0] == 0.0
