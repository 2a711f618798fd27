"""Group statistics and hit probability: against brute force on kept samples, a
Monte Carlo estimate of the hit probability, and closed forms."""
import json
import math

import numpy as np
import pytest

import shoulderfire as sf
from shoulderfire.analyses import montecarlo, sensitivity
from shoulderfire.metrics.group import columns, extreme_spread, mpi, radius_quantile
from shoulderfire.metrics.shot_probability import hit_probability
from shoulderfire.util.sketch import PointSketch


def test_point_sketch_distances_within_their_bound():
    rng = np.random.default_rng(9)
    p = rng.normal([0.3, 0.5], [0.05, 0.3], (200_000, 2))
    sk = PointSketch(center=tuple(p[:1000].mean(axis=0)))
    for a in range(0, len(p), 7000):
        sk.add(p[a:a + 7000])
    for point in (tuple(p.mean(axis=0)), (0.0, 0.0)):
        r = np.hypot(*(p - point).T)
        for q in (0.5, 0.9):
            exact = np.quantile(r, q, method="lower")
            assert abs(sk.radius_quantile(point, q) - exact) <= sk.error_bound(exact, point)
        assert abs(sk.mean_radius(point) - r.mean()) <= sk.error_bound(r.mean(), point)


@pytest.fixture(scope="module")
def population():
    target = sf.Target(width=0.5, height=1.0, dispersion_mrad=0.8)
    dists = {"K1": "normal:rel_sd=0.2", "e": "normal:rel_sd=0.4", "C3": "uniform:rel=0.3"}
    return montecarlo.run(dists=dists, n=9000, seed=4, keep="all", model="spatial", target=target,
                          progress=False), target


def test_population_group_statistics_equal_brute_force(population):
    res, target = population
    g = res.summary["group"]
    out = res.outputs
    pts = np.stack([100 * np.tan(out["launch_angles_h"]), 100 * np.tan(out["launch_angles"])], axis=-1)
    flat = pts.reshape(-1, 2)
    mpi = flat.mean(axis=0)
    assert (g["mpi_h"], g["mpi_v"]) == pytest.approx(tuple(mpi), rel=1e-12)
    assert (g["sd_h"], g["sd_v"]) == pytest.approx(tuple(flat.std(axis=0, ddof=1)), rel=1e-10)
    r = np.hypot(*(flat - mpi).T)
    for key, exact in (("r50", np.quantile(r, 0.5, method="lower")), ("r90", np.quantile(r, 0.9, method="lower")),
                       ("mean_radius", r.mean())):
        assert abs(g[key] - exact) <= g[f"{key}_error_bound"], key
        assert g[f"{key}_error_bound"] < 2e-3 * exact
    cep = np.quantile(np.hypot(*flat.T), 0.5, method="lower")
    assert abs(g["cep50"] - cep) <= g["cep50_error_bound"]
    es = extreme_spread(pts)
    assert g["extreme_spread"]["mean"] == pytest.approx(es.mean(), rel=1e-12)
    assert g["extreme_spread"]["p95"] == pytest.approx(np.quantile(es, 0.95, method="lower"), rel=2e-4)
    np.testing.assert_allclose(g["track_h"], pts[..., 0].mean(axis=0), rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(g["track_v"], pts[..., 1].mean(axis=0), rtol=1e-12, atol=1e-15)
    # Hits: the population mean of the per-shooter analytic probabilities.
    prob = hit_probability(target, pts, 100.0)
    np.testing.assert_allclose(res.summary["hits"]["per_shot"], prob.mean(axis=0), rtol=1e-12)
    assert res.summary["hits"]["any"] == pytest.approx((1 - np.prod(1 - prob, axis=1)).mean(), rel=1e-12)
    assert "R50 / R90 about the MPI" in res.report() and "P(at least one hit)" in res.report()


def test_population_group_is_chunk_and_executor_invariant(population):
    from concurrent.futures import ThreadPoolExecutor

    res, target = population
    kw = dict(dists={"K1": "normal:rel_sd=0.2", "e": "normal:rel_sd=0.4", "C3": "uniform:rel=0.3"}, n=9000,
              seed=4, model="spatial", target=target, progress=False)
    with ThreadPoolExecutor(2) as ex:
        other = montecarlo.run(chunk=4096, executor=ex, **kw)
    assert json.dumps(other.to_dict(), sort_keys=True) == json.dumps(res.to_dict(), sort_keys=True)


def test_per_burst_statistics_match_brute_force():
    rng = np.random.default_rng(3)
    pts = rng.normal(size=(50, 7, 2))
    for i in range(50):
        d = [math.dist(a, b) for a in pts[i] for b in pts[i]]
        assert extreme_spread(pts)[i] == pytest.approx(max(d), rel=1e-14)
        r = np.hypot(*(pts[i] - pts[i].mean(axis=0)).T)
        assert radius_quantile(pts, 0.9)[i] == pytest.approx(np.percentile(r, 90), rel=1e-14)


def test_group_columns_over_the_rounds_fired_match_brute_force():
    # The core's one pass (MPI, mean radius, ES) against math.dist over each burst's fired
    # rounds, with rounds not fired (either coordinate NaN), one round fired and none.
    rng = np.random.default_rng(11)
    pts = rng.normal(scale=0.3, size=(300, 9, 2)) + rng.normal(size=(300, 1, 2))
    pts[rng.random((300, 9)) < 0.3, rng.integers(0, 2)] = np.nan
    pts[0, 1:] = np.nan
    pts[1] = np.nan
    cols = columns(pts)
    for i in range(300):
        fired = [p for p in pts[i] if not np.isnan(p).any()]
        if not fired:
            assert np.isnan(cols[i]).all()
            continue
        m = np.mean(fired, axis=0)
        assert cols[i, :2] == pytest.approx(m, rel=1e-13, abs=1e-15)
        assert cols[i, 2] == pytest.approx(np.mean([math.dist(p, m) for p in fired]), rel=1e-13, abs=1e-15)
        assert cols[i, 3] == pytest.approx(max(math.dist(a, b) for a in fired for b in fired), rel=1e-14)
    assert cols[0, 2:].tolist() == [0.0, 0.0]
    assert np.array_equal(mpi(pts), cols[:, :2], equal_nan=True)
    assert np.array_equal(extreme_spread(pts), cols[:, 3], equal_nan=True)
    with pytest.raises(ValueError, match=r"shape \(N, rounds, 2\)"):
        columns(np.zeros((3, 2)))


def test_which_stance_parameter_most_raises_the_hit_probability():
    # The example: OAT of the 3-round expected hits on a 0.5 m x 1.0 m target at 100 m.
    target = sf.Target(width=0.5, height=1.0, dispersion_mrad=1.0)
    res = sensitivity.oat(names=("K2", "C2", "e", "K3", "C3"), points=5, objective="hit_expected", model="spatial",
                          target=target)
    assert set(res.ranking) == {"K2", "C2", "e", "K3", "C3"}
    base = sf.simulate_batch(sf.SpatialParams()).output("hit_expected", 100.0, target)[0]
    assert res.base_objective == pytest.approx(base, rel=1e-14)
    assert all(0.0 <= v <= 3.0 for c in res.curves.values() for v in c)
    # Which one, found independently: each parameter swept over the same +-50 % grid by
    # separate batches, ranked by the spread of the expected hits it causes.
    p0 = sf.SpatialParams()
    spread = {}
    for name in ("K2", "C2", "e", "K3", "C3"):
        grid = getattr(p0, name) * (1.0 + 0.5 * np.linspace(-1.0, 1.0, 5))
        hits = sf.simulate_batch({name: grid}, base=p0).output("hit_expected", 100.0, target)
        spread[name] = hits.max() - hits.min()
    assert res.ranking[0] == max(spread, key=spread.get)
    assert list(res.ranking) == sorted(spread, key=spread.get, reverse=True)






