"""The probability that a shot hits a target (metrics/shot_probability.py): against
sampling the dispersion, closed forms (the circle's noncentral chi-square, the indicator
without dispersion) and adaptive quadrature of the ellipse."""
import math
import warnings

import numpy as np
import pytest
from scipy import stats

import shoulderfire as sf
from shoulderfire.metrics.shot_probability import hit_probability


@pytest.mark.parametrize("shape", ["rectangle", "ellipse"])
def test_hit_probability_matches_sampling_the_dispersion(shape):
    rng = np.random.default_rng(5)
    target = sf.Target(width=0.5, height=1.0, shape=shape, center_h=0.05, center_v=-0.1, dispersion_mrad=2.0)
    pts = np.column_stack([rng.uniform(-0.5, 0.6, 12), rng.uniform(-0.8, 0.7, 12)])
    p = hit_probability(target, pts, 150.0)
    s = 150.0 * 2e-3
    n = 400_000
    for (h, v), pk in zip(pts, p):
        x = h + s * rng.standard_normal(n) - 0.05
        y = v + s * rng.standard_normal(n) + 0.1
        inside = (np.abs(x) <= 0.25) & (np.abs(y) <= 0.5) if shape == "rectangle" \
            else (x / 0.25) ** 2 + (y / 0.5) ** 2 <= 1
        est = inside.mean()
        assert abs(pk - est) < 5 * math.sqrt(max(est * (1 - est), 1e-6) / n) + 1e-5, (h, v, pk, est)


@pytest.mark.filterwarnings("ignore::shoulderfire.ParameterWarning")  # implausible on purpose
@pytest.mark.parametrize("sd_mrad", [0.05, 1.0, 20.0])
def test_circle_hit_probability_is_the_noncentral_chi_square(sd_mrad):
    # A circle of radius a under N(p, s^2 I): P = ncx2.cdf((a/s)^2, 2, (|p|/s)^2).
    target = sf.Target(width=0.6, height=0.6, shape="ellipse", dispersion_mrad=sd_mrad)
    s = 100.0 * sd_mrad * 1e-3
    pts = np.array([[0.0, 0.0], [0.1, 0.2], [0.29, 0.0], [0.3, 0.05], [0.5, -0.6], [-0.21, 0.2]])
    want = stats.ncx2.cdf((0.3 / s) ** 2, 2, (np.hypot(*pts.T) / s) ** 2)
    np.testing.assert_allclose(hit_probability(target, pts, 100.0), want, rtol=2e-9, atol=1e-12)


def test_hit_probability_without_dispersion_is_the_indicator_and_inputs_are_checked():
    rect = sf.Target(width=0.5, height=1.0)
    np.testing.assert_array_equal(hit_probability(rect, [[0.25, 0.5], [0.26, 0.0], [0.0, -0.51]], 100.0),
                                  [1.0, 0.0, 0.0])
    ell = sf.Target(width=0.5, height=1.0, shape="ellipse")
    np.testing.assert_array_equal(hit_probability(ell, [[0.2, 0.2], [0.2, 0.4]], 100.0), [1.0, 0.0])
    for bad in ({"width": 0.0}, {"height": -1.0}, {"shape": "circle"}, {"dispersion_mrad": -1.0},
                {"center_h": math.nan}):
        with pytest.raises(sf.InputError):
            sf.Target(**bad)
    with pytest.raises(sf.InputTypeError):
        sf.Target(width="wide")
    with pytest.raises(sf.InputTypeError, match="Target"):
        sf.simulate_batch({"K1": [2e3]}).output("hit_any", 100.0, target={"width": 1})
    with pytest.raises(sf.InputError, match="needs a target"):
        sf.simulate().hit_probability(None)


def test_expected_hits_and_any_hit_from_sampling_whole_bursts():
    target = sf.Target(width=0.5, height=1.0, dispersion_mrad=1.0)
    b = sf.simulate_batch({"K1": [1500.0, 2500.0]}, model="spatial")
    pts = b.impact_points(100.0)
    rng = np.random.default_rng(2)
    n = 200_000
    noisy = pts[:, None] + 0.1 * rng.standard_normal((2, n, 3, 2))
    inside = (np.abs(noisy[..., 0]) <= 0.25) & (np.abs(noisy[..., 1]) <= 0.5)
    np.testing.assert_allclose(b.output("hit_expected", 100.0, target), inside.sum(-1).mean(-1), atol=0.01)
    np.testing.assert_allclose(b.output("hit_any", 100.0, target), inside.any(-1).mean(-1), atol=0.005)


def _ellipse_reference(h, v, a, b, s):
    """P(shot in the ellipse) by adaptive quadrature (scipy.integrate.quad) along the
    ellipse's long axis, the inner integral over the short axis in closed form: an
    independent order of integration from the package's."""
    import math
    import warnings

    from scipy import integrate
    from scipy.special import ndtr

    if b < a:  # integrate along the long axis: swap the roles of h and v
        h, v, a, b = v, h, b, a

    def inner(y):
        x = a * math.sqrt(max(0.0, 1 - (y / b) ** 2))
        density = math.exp(-0.5 * ((y - v) / s) ** 2) / (s * math.sqrt(2 * math.pi))
        return density * (ndtr((x - h) / s) - ndtr((-x - h) / s))

    lo, hi = max(-b, v - 9 * s), min(b, v + 9 * s)
    if lo >= hi:
        return 0.0
    pts = [p for p in (v - 3 * s, v, v + 3 * s) if lo < p < hi]
    for c in (abs(h), abs(h) - 3 * s, abs(h) + 3 * s, abs(h) - s, abs(h) + s):
        if 0 <= c < a:
            yy = b * math.sqrt(1 - (c / a) ** 2)
            pts += [p for p in (yy, -yy) if lo < p < hi]
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # a reference that did not converge is no reference
        r, _ = integrate.quad(inner, lo, hi, points=sorted(set(pts)) or None, epsabs=1e-15, epsrel=1e-13, limit=2000)
    return r


def test_ellipse_hit_probability_is_accurate_for_any_aspect_ratio_and_dispersion():
    # The stated bound (shot_probability.py): absolute error below 1e-9, here on random targets with
    # aspect ratios 1e-4..1e4, dispersions 1e-5..10 of an axis and shots inside and outside.
    from scipy.integrate import IntegrationWarning

    rng = np.random.default_rng(20)
    worst, checked = 0.0, 0
    for _ in range(400):
        a = 10 ** rng.uniform(-3, 1)
        b = a * 10 ** rng.uniform(-4, 4)
        s = 10 ** rng.uniform(-5, 1)
        if rng.random() < 0.5:
            a, b = b, a
        h, v = rng.uniform(-1.5, 1.5) * a, rng.uniform(-1.5, 1.5) * b
        try:
            ref = _ellipse_reference(h, v, a, b, s)
        except IntegrationWarning:
            continue
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", sf.ParameterWarning)  # targets of 1e-4 m to 10 km, on purpose
            target = sf.Target(width=2 * a, height=2 * b, shape="ellipse", dispersion_mrad=s * 10.0)  # R = 100 m
            got = float(hit_probability(target, np.array([h, v]), 100.0))
        worst = max(worst, abs(got - ref))
        checked += 1
    assert checked > 300 and worst < 1e-9, (checked, worst)
    # The case of the adversarial pass: far taller than wide (the old 96 nodes were 0.4 % off).
    tall = sf.Target(width=0.06, height=4.0, shape="ellipse", dispersion_mrad=0.05)
    assert float(hit_probability(tall, np.array([0.0, 1.9]), 100.0)) == pytest.approx(
        _ellipse_reference(0.0, 1.9, 0.03, 2.0, 0.005), abs=1e-9)


def test_hit_probability_refuses_a_bad_range():
    target = sf.Target()
    for bad in (-100.0, 0.0, float("nan")):
        with pytest.raises(sf.InputError, match="range_m"):
            hit_probability(target, np.zeros((3, 2)), bad)


def test_the_closed_form_on_rectangles_is_the_product_of_normal_cdfs_and_the_kernels():
    """Rectangles take the core's closed form (its SIMD Phi). Against scipy's ndtr written
    out here (independent: cephes), to rounding; against the range card's loop (one shot,
    no shared shift: one node of weight 1, P(1 hit)), to the bit, as both use one Phi. Zero
    sds (the point itself, the closed rectangle), non-finite points and bad sds too."""
    from scipy.special import ndtr

    from shoulderfire import _core
    from shoulderfire.metrics.shot_probability import shot_probability

    rng = np.random.default_rng(8)
    target = sf.Target.named("standing")
    rects = np.ascontiguousarray(target.rectangles())
    means = rng.normal(0.0, 0.6, (203, 1, 2))
    sds = np.abs(rng.normal(0.0, 0.3, (203, 2))) + 1e-3
    ours = shot_probability(target, means[:, 0], sds[:, 0], sds[:, 1])
    h, v = means[:, 0, 0], means[:, 0, 1]
    want = sum((ndtr((h1 - h) / sds[:, 0]) - ndtr((h0 - h) / sds[:, 0]))
               * (ndtr((v1 - v) / sds[:, 1]) - ndtr((v0 - v) / sds[:, 1])) for h0, h1, v0, v1 in rects)
    np.testing.assert_allclose(ours, want, rtol=0, atol=1e-14)
    assert 0.05 < ours.mean() < 0.95  # shots on and off the figure, not a trivial 0 or 1
    one, zero = np.ones((203, 1)), np.zeros((203, 1))
    core = _core.hit_distribution(means, sds, zero, one, zero, one, rects)
    np.testing.assert_array_equal(core[:, 1], ours)
    # sd 0: the point itself, on the closed rectangle (an edge hits); a NaN point is NaN.
    edge = np.array([[rects[0, 0], -0.5], [0.0, rects[2, 3]], [0.3, 0.0], [np.nan, 0.0]])
    np.testing.assert_array_equal(shot_probability(target, edge, 0.0, 0.0)[:3], [1.0, 1.0, 0.0])
    assert np.isnan(shot_probability(target, edge, 0.1, 0.1)[3])
    with pytest.raises(sf.InputError, match="sds must be >= 0"):
        shot_probability(target, edge[:3], -0.1, 0.1)
