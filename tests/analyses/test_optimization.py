"""Design optimisation finds known optima: a root found by brentq, a monotone bound,
brute-force grids (plain and over a fixed population)."""
import json

import numpy as np
import pytest
from scipy.optimize import brentq

import shoulderfire as sf
from shoulderfire.analyses.optimization import Robust
from shoulderfire.command.cli import main


def test_optimize_finds_the_zero_climb_lever_arm():
    res = sf.optimize("theta_end", vary={"delta_p": (-0.05, 0.05)}, seed=1, maxiter=40, rtol=1e-10, atol=1e-13)
    root = brentq(lambda d: sf.simulate(sf.Params(delta_p=d), rtol=1e-10, atol=1e-13).theta_end,
                  -0.05, 0.05, xtol=1e-12)
    assert res.values["delta_p"] == pytest.approx(root, abs=1e-6)
    assert res.fun < 1e-8 and res.params.delta_p == res.values["delta_p"]
    assert res.history.size == res.nit and (np.diff(res.history) <= 0).all()


def test_optimize_finds_the_compensator_that_zeroes_the_last_shots_climb():
    # A muzzle device's vertical ports as the design variable: the kappa_v at which the
    # last shot leaves on the aim line, against brentq on single solves.
    burst = sf.Burst(rounds=5)
    res = sf.optimize("climb_last", vary={"kappa_v": (0.0, 0.1)}, burst=burst, seed=1, maxiter=40, rtol=1e-10,
                      atol=1e-13, progress=False)
    root = brentq(lambda kv: sf.simulate(burst=burst.replace(kappa_v=kv), rtol=1e-10, atol=1e-13).climb_last,
                  0.0, 0.1, xtol=1e-12)
    assert res.values["kappa_v"] == pytest.approx(root, abs=1e-6)
    assert 0.0 < root < 0.1  # inside the bounds: the optimiser has a root to find
    assert res.fun < 1e-7


def test_optimize_at_a_bound_and_spread():
    # Peak recoil falls monotonically with shoulder stiffness: the optimum is the upper bound.
    grid = np.linspace(1000, 4000, 7)
    peaks = sf.simulate_batch({"K1": grid}).peak_recoil
    assert (np.diff(peaks) < 0).all()
    res = sf.optimize("peak_recoil", vary={"K1": (1000, 4000)}, seed=2, maxiter=30)
    assert res.values["K1"] == pytest.approx(4000, rel=1e-4)
    # The burst spread over a 2-D design against a brute-force grid.
    res2 = sf.optimize("spread", vary={"C2": (30, 130), "K2": (20, 100)}, seed=3, maxiter=60)
    c2, k2 = np.meshgrid(np.linspace(30, 130, 21), np.linspace(20, 100, 17))
    b = sf.simulate_batch({"C2": c2.ravel(), "K2": k2.ravel()})
    off = 100 * np.tan(b.launch_angles)
    assert res2.fun <= (off.max(axis=1) - off.min(axis=1)).min() + 1e-9


def test_robust_optimum_matches_a_population_grid():
    robust = {"dists": {"C2": "lognormal:rel_sd=0.3", "K1": "normal:rel_sd=0.2"}, "n": 48, "seed": 4}
    res = sf.optimize("theta_end", vary={"delta_p": (-0.05, 0.05)}, robust=robust, seed=1, maxiter=40)
    # Independent: the same population drawn the same way, the mean |theta_end| on a grid.
    from shoulderfire.analyses.montecarlo import normalize_seed
    from shoulderfire.inputs.distributions import from_spec

    u = np.random.Generator(np.random.PCG64(normalize_seed(4))).random((48, 2))
    base = sf.Params()
    pop = {"C2": from_spec("lognormal:rel_sd=0.3").resolve(base.C2).ppf(u[:, 0]),
           "K1": from_spec("normal:rel_sd=0.2").resolve(base.K1).ppf(u[:, 1])}
    grid = np.linspace(-0.05, 0.05, 201)
    cols = {"delta_p": np.repeat(grid, 48), "C2": np.tile(pop["C2"], grid.size), "K1": np.tile(pop["K1"], grid.size)}
    mean_abs = np.abs(sf.simulate_batch(cols).theta_end).reshape(grid.size, 48).mean(axis=1)
    assert res.fun <= mean_abs.min() + 1e-9
    assert abs(res.values["delta_p"] - grid[mean_abs.argmin()]) <= 0.0006
    # The typed form is the same request: the same optimum, bit for bit.
    typed = sf.optimize("theta_end", vary={"delta_p": (-0.05, 0.05)}, seed=1, maxiter=40,
                        robust=Robust(dists=robust["dists"], n=48, seed=4))
    assert (typed.fun, typed.values) == (res.fun, res.values) and typed.robust_stat == "mean"


@pytest.mark.parametrize("bad, message", [
    (dict(stat="q95"), "'mean' or 'pNN'"), (dict(stat="p150"), r"\[0, 100\]"), (dict(n=1), "robust\\['n'\\]"),
    (dict(dists=["K1"]), "robust.dists"),
])
def test_a_bad_robust_population_is_named_when_it_is_made(bad, message):
    with pytest.raises(sf.InputError, match=message):
        Robust(**bad)
    with pytest.raises(sf.InputError, match="unknown key"):
        sf.optimize(vary={"K2": (30.0, 90.0)}, robust={"dist": {"K1": "normal:rel_sd=0.1"}})


@pytest.mark.filterwarnings("ignore::shoulderfire.ParameterWarning")  # implausible on purpose
def test_optimize_errors_and_cli(capsys):
    with pytest.raises(sf.InputError, match="`vary` must map"):
        sf.optimize(vary={})
    with pytest.raises(sf.InputError, match="low < high"):
        sf.optimize(vary={"K1": (3, 1)})
    with pytest.raises(sf.InputError, match="`objective`: unknown output"):
        sf.optimize("accuracy", vary={"K1": (1, 2)})
    with pytest.raises(sf.InputError, match="both design variables and population"):
        sf.optimize(vary={"K1": (1000, 3000)}, robust={"dists": {"K1": "normal:rel_sd=0.1"}})
    assert main(["optimize", "--vary", "K1=1000:4000", "--objective", "spread", "--seed", "1",
                 "--maxiter", "10", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["values"]["K1"] == pytest.approx(4000, rel=1e-3)
    assert main(["optimize", "--vary", "K1=a:b"]) == 2
