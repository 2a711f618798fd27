"""Monte Carlo: samples follow their distributions, the summary equals direct
computations, and nothing depends on chunking or threads."""
import math

import numpy as np
import pytest

import shoulderfire as sf
from shoulderfire.analyses import montecarlo as mc
from shoulderfire.inputs.distributions import LogNormal, Normal, Uniform, from_spec
from shoulderfire.util.sketch import QuantileSketch

DISTS = {"K1": "normal:rel_sd=0.15", "C2": {"dist": "lognormal", "rel_sd": 0.25},
         "impulse": Uniform(rel=0.1)}


def test_mean_matches_a_direct_loop():
    res = mc.run(dists=DISTS, n=300, seed=7, keep="all", progress=False)
    thetas, shots = [], []
    for i in range(res.n):
        p = sf.Params(K1=res.samples["K1"][i], C2=res.samples["C2"][i])
        single = sf.simulate(p, sf.Burst(impulse=res.samples["impulse"][i]))
        thetas.append(single.theta_end)
        shots.append(single.launch_angles)  # where the bullets go
    thetas, shots = np.array(thetas), np.array(shots)
    np.testing.assert_array_equal(res.outputs["theta_end"], thetas)
    s = res.summary
    assert s["theta_end"]["mean"] == pytest.approx(thetas.mean(), rel=1e-12)
    assert s["theta_end"]["sd"] == pytest.approx(thetas.std(ddof=1), rel=1e-10)
    off = 100.0 * np.tan(shots)
    assert s["impact"]["mpi"] == pytest.approx(off.mean(), rel=1e-12)
    assert s["impact"]["vertical_sd"] == pytest.approx(off.std(ddof=1), rel=1e-10)
    np.testing.assert_allclose(s["impact"]["per_shot_mean"], off.mean(axis=0), rtol=1e-12)
    # Sketch-based numbers to the sketch's 1e-4 relative accuracy.
    r50 = np.median(np.abs(off - off.mean()))
    assert s["impact"]["r50"] == pytest.approx(r50, rel=2e-3)
    assert s["impact"]["cep50"] == pytest.approx(np.median(np.abs(off)), rel=2e-3)
    assert s["theta_end"]["percentiles"][50] == pytest.approx(np.percentile(thetas, 50), rel=5e-3)
    spread = off.max(axis=1) - off.min(axis=1)
    assert s["burst_spread"]["mean"] == pytest.approx(spread.mean(), rel=1e-12)


def test_invariant_to_chunk_size_and_threads():
    kw = dict(dists=DISTS, n=10_000, seed=11, progress=False)
    a = mc.run(**kw)
    b = mc.run(chunk=1, threads=1, **kw)        # one block per batch
    c = mc.run(chunk=9000, threads=2, **kw)
    assert a.summary == b.summary == c.summary
    full = mc.run(keep="all", **kw)
    part = mc.run(keep="all", **{**kw, "n": 5000})
    # The first 5000 samples do not depend on n either.
    np.testing.assert_array_equal(full.samples["K1"][:5000], part.samples["K1"])


def test_seeds():
    kw = dict(dists={"K1": "normal:rel_sd=0.1"}, n=50, keep="all", progress=False)
    r1 = mc.run(seed=np.random.SeedSequence(5), **kw)
    r2 = mc.run(seed=5, **kw)
    np.testing.assert_array_equal(r1.samples["K1"], r2.samples["K1"])
    fresh = mc.run(**kw)
    again = mc.run(seed=fresh.seed_entropy, **kw)
    np.testing.assert_array_equal(fresh.samples["K1"], again.samples["K1"])
    g = mc.run(seed=np.random.default_rng(3), **kw)
    assert not np.array_equal(g.samples["K1"], r2.samples["K1"])
    with pytest.raises(sf.InputError, match="`seed`"):
        mc.run(seed="abc", **kw)


def _draw(dist, base, n=400_000, seed=0):
    u = np.random.default_rng(seed).random(n)
    return dist.resolve(base).ppf(u)


def test_distributions_have_their_moments():
    x = _draw(Normal(rel_sd=0.1), 2000.0)
    assert x.mean() == pytest.approx(2000.0, rel=1e-3) and x.std() == pytest.approx(200.0, rel=5e-3)
    x = _draw(LogNormal(sd=30.0), 100.0)
    assert x.mean() == pytest.approx(100.0, rel=2e-3) and x.std() == pytest.approx(30.0, rel=1e-2)
    assert x.min() > 0
    x = _draw(Uniform(low=1.0, high=3.0), 0.0)
    assert x.min() >= 1.0 and x.max() <= 3.0 and x.mean() == pytest.approx(2.0, rel=2e-3)
    # A normal truncated to [mean, inf) is the half-normal: mean + sd sqrt(2/pi).
    x = _draw(Normal(mean=10.0, sd=2.0, low=10.0), 0.0)
    assert x.min() >= 10.0 and x.mean() == pytest.approx(10.0 + 2.0 * math.sqrt(2 / math.pi), rel=2e-3)
    x = _draw(LogNormal(rel_sd=0.5, high=1.0), 1.0)
    assert x.max() <= 1.0


@pytest.mark.parametrize("spec,match", [
    ("gauss:sd=1", "`dist` must be one of"),
    ("normal", "exactly one of `sd` and `rel_sd`"),
    ("normal:sd=1,rel_sd=0.1", "exactly one of"),
    ("normal:sd=-1", "`sd` must be finite and > 0"),
    ("normal:sd=x", "is not a number"),
    ("normal:sd", "expected key=value"),
    ({"dist": "uniform", "rel": 0.1, "low": 0}, "either `rel` or `low` and `high`"),
    ({"dist": "uniform"}, "give `low` and `high`"),
    ({"dist": "normal", "sd": 1, "width": 2}, "unknown key"),
    ({"dist": "normal", "sd": 1, "low": 3, "high": 1}, "low < high"),
    ({"dist": "lognormal", "mean": -1.0, "sd": 1.0}, "`mean` must be finite and > 0"),
])
def test_bad_distributions(spec, match):
    with pytest.raises(sf.InputError, match=match):
        from_spec(spec, "K1").resolve(2000.0)


def test_bad_runs():
    with pytest.raises(sf.InputError, match="non-empty mapping"):
        mc.run(dists={}, n=10)
    with pytest.raises(sf.InputError, match="`n` must be an integer >= 1"):
        mc.run(dists=DISTS, n=0)
    with pytest.raises(sf.InputError, match="unknown field"):
        mc.run(dists={"K5": "normal:sd=1"}, n=10)
    with pytest.raises(sf.InputError, match="`keep`"):
        mc.run(dists=DISTS, n=10, keep="some")
    with pytest.raises(sf.InputError, match="truncation"):
        mc.run(dists={"K1": {"dist": "normal", "mean": 0.0, "sd": 1.0, "low": 50.0, "high": 60.0}}, n=10)


def test_failures_are_counted_not_hidden():
    res = mc.run(dists={"K1": "normal:rel_sd=0.1"}, n=20, seed=1, max_steps=10, progress=False)
    assert res.summary["n_ok"] == 0
    assert res.summary["failures"]["max_steps_reached"] == 20
    assert math.isnan(res.summary["theta_end"]["mean"])


def test_sketch_quantiles_within_relative_accuracy():
    rng = np.random.default_rng(0)
    v = np.concatenate([rng.normal(0.01, 0.003, 50_000), -rng.lognormal(0, 1, 20_000), np.zeros(100)])
    s1, s2 = QuantileSketch(), QuantileSketch()
    s1.add(v[:30_000])
    s2.add(v[30_000:])
    s1.merge(s2)
    whole = QuantileSketch()
    whole.add(v)
    np.testing.assert_array_equal(s1.counts, whole.counts)
    q = np.array([0.01, 0.1, 0.3, 0.5, 0.9, 0.99])
    exact = np.quantile(v, q, method="lower")
    np.testing.assert_allclose(whole.quantile(q), exact, rtol=1.01e-4, atol=1e-15)
