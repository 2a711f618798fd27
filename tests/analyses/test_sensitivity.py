"""OAT, Sobol and Morris against independent computations."""
import math

import numpy as np
import pytest
from SALib.test_functions import Ishigami

import shoulderfire as sf
from reference_model import PAPER, solve_reference
from shoulderfire.analyses.sensitivity import morris, morris_indices, oat, sobol, sobol_indices


def test_oat_spreads_and_ranking_match_scipy_reference():
    # Three points per sweep: 0.5, 1.0, 1.5 x base; theta_end by scipy's DOP853.
    res = oat(points=3, rtol=1e-10, atol=1e-13)
    ref_spread = {}
    for name in ("K1", "K2", "C1", "C2"):
        thetas = []
        for f in (0.5, 1.0, 1.5):
            y, _ = solve_reference({name: PAPER[name] * f}, rtol=1e-11, atol=1e-14)
            thetas.append(y[1])
        np.testing.assert_allclose(res.curves[name], thetas, rtol=1e-7)
        t = np.tan(thetas)
        ref_spread[name] = 100.0 * (t.max() - t.min())
        assert res.spread[name] == pytest.approx(ref_spread[name], rel=1e-6)
    assert res.ranking == sorted(ref_spread, key=lambda n: -ref_spread[n])
    # The paper's ranking, C2 > C1 > K1 > K2, is reproduced.
    assert res.ranking == ["C2", "C1", "K1", "K2"]
    np.testing.assert_allclose(res.factors["K1"], [0.5, 1.0, 1.5])


def test_oat_any_field_and_objective():
    res = oat(names=("impulse", "MA"), objective="peak_recoil", points=4, span=0.2)
    for name, values in res.values.items():
        for v, y in zip(values, res.curves[name]):
            single = sf.simulate(**({"burst": sf.Burst(impulse=v)} if name == "impulse"
                                    else {"params": sf.Params(MA=v)}))
            assert y == single.peak_recoil
        # A length objective: the spread is max - min (m), no range factor.
        assert res.spread[name] == pytest.approx(res.curves[name].max() - res.curves[name].min())
    shot = oat(names=("K1",), objective="shot_spread", points=3)
    direct = [np.ptp(sf.simulate(sf.Params(K1=k)).shot_angles) for k in (1000, 2000, 3000)]
    np.testing.assert_allclose(shot.curves["K1"], direct, rtol=1e-12)


def test_oat_bounds_and_errors():
    res = oat(names=("theta0",), bounds={"theta0": (-0.1, 0.1)}, points=3)
    np.testing.assert_allclose(res.values["theta0"], [-0.1, 0.0, 0.1])
    with pytest.raises(sf.InputError, match="base value 0"):
        oat(names=("theta0",))
    with pytest.raises(sf.InputError, match="unknown field"):
        oat(names=("K7",))
    with pytest.raises(sf.InputError, match="`span` must be"):
        oat(span=0)
    with pytest.raises(sf.InputError, match="`points` must be an integer >= 2"):
        oat(points=1)
    with pytest.raises(sf.InputError, match="`objective`: unknown output"):
        oat(objective="accuracy")
    with pytest.raises(sf.InputError, match=r"row \d+: `MA` must be finite and > 0"):
        oat(names=("MA",), span=1.0, points=3)


def test_oat_outputs():
    res = oat(points=3)
    frame = res.to_frame()
    assert len(frame) == 12 and set(frame.columns) == {"parameter", "factor", "value", "theta_end"}
    d = res.to_dict()
    assert d["ranking"] == res.ranking and len(d["parameters"]["K1"]["objective"]) == 3


ISHIGAMI_S1 = np.array([0.3139, 0.4424, 0.0])
ISHIGAMI_ST = np.array([0.5576, 0.4424, 0.2437])


def test_sobol_on_ishigami_matches_analytic_indices():
    problem = {"num_vars": 3, "names": ["x1", "x2", "x3"], "bounds": [[-math.pi, math.pi]] * 3}
    out = sobol_indices(problem, Ishigami.evaluate, 2 ** 13, seed=3)
    np.testing.assert_allclose(out["res"]["S1"], ISHIGAMI_S1, atol=0.03)
    np.testing.assert_allclose(out["res"]["ST"], ISHIGAMI_ST, atol=0.03)


def test_morris_on_a_linear_function_is_exact():
    # For y = sum a_i x_i the elementary effect of x_i on the unit-scaled grid is
    # a_i (high_i - low_i) exactly, with zero spread.
    a = np.array([3.0, -1.0, 0.5])
    bounds = [[0.0, 2.0], [1.0, 5.0], [-1.0, 1.0]]
    problem = {"num_vars": 3, "names": ["a", "b", "c"], "bounds": bounds}
    out = morris_indices(problem, lambda x: x @ a, 20, seed=1)
    width = np.diff(bounds, axis=1).ravel()
    np.testing.assert_allclose(out["res"]["mu"], a * width, rtol=1e-10)
    np.testing.assert_allclose(out["res"]["mu_star"], np.abs(a) * width, rtol=1e-10)
    np.testing.assert_allclose(out["res"]["sigma"], 0.0, atol=1e-9)


def test_sobol_and_morris_on_the_model():
    res = sobol(n=256, seed=2)
    assert res.ranking()[0] == "C2"
    assert res.indices["ST"][res.names.index("C2")] > 0.6
    assert set(res.to_frame().columns) == {"S1", "S1_conf", "ST", "ST_conf"}
    assert res.n_evaluations == 256 * (4 + 2)
    # Cross-check the variance share of C2 with a brute-force estimate: Var(E[Y|C2]) / Var(Y)
    # from a grid of conditional means (independent of SALib's estimator).
    rng = np.random.default_rng(0)
    base = sf.Params()
    c2 = np.linspace(0.5, 1.5, 24) * base.C2
    inner = 96
    cols = {"C2": np.repeat(c2, inner)}
    for n in ("K1", "K2", "C1"):
        cols[n] = getattr(base, n) * rng.uniform(0.5, 1.5, c2.size * inner)
    y = sf.simulate_batch(cols).theta_end.reshape(c2.size, inner)
    s1_c2 = y.mean(axis=1).var() / y.var()
    assert res.indices["S1"][res.names.index("C2")] == pytest.approx(s1_c2, abs=0.12)
    m = morris(trajectories=20, seed=1)
    assert m.ranking()[0] == "C2" and m.n_evaluations == 20 * 5


def test_sobol_second_order_and_failures():
    res = sobol(names=("K1", "C2"), n=64, seed=1, second_order=True)
    assert res.S2.shape == (2, 2)
    with pytest.raises(RuntimeError, match="solves failed"):
        sobol(names=("K1",), n=4, max_steps=10)
    with pytest.raises(sf.InputError, match="power of 2"):
        sobol(n=100)
    with pytest.raises(sf.InputError, match="`levels` must be an even integer"):
        morris(levels=3)
