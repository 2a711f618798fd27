"""Calibration recovers known parameters within their standard errors and flags
what the data cannot identify; optimisation finds known optima."""
import warnings

import numpy as np
import pytest
from scipy.optimize import brentq

import shoulderfire as sf
from shoulderfire.cli import main

T = np.linspace(0.0, 0.3, 151)
SIGMA = {"recoil": 0.2e-3, "velocity": 0.02, "pitch": 0.05e-3}


def _synthetic(true, burst=None, seed=0, channels=("recoil", "velocity", "pitch")):
    r = sf.simulate(true, burst, t_eval=T, rtol=1e-11, atol=1e-14)
    rng = np.random.default_rng(seed)
    clean = {"recoil": r.recoil, "velocity": r.xdot, "pitch": r.pitch}
    return {"t": T, **{c: clean[c] + rng.normal(0, SIGMA[c], T.size) for c in channels}}


def test_recovers_known_parameters_within_standard_errors():
    true = sf.Params(K1=2600.0, C1=240.0, K2=40.0, C2=50.0)
    misses = []
    for seed in range(4):
        res = sf.calibrate(_synthetic(true, seed=seed), weights={c: 1 / s for c, s in SIGMA.items()})
        assert res.success and res.identifiable
        for n in res.names:
            misses.append(abs(res.values[n] - getattr(true, n)) / res.stderr[n])
        assert res.residual_rms["recoil"] == pytest.approx(SIGMA["recoil"], rel=0.2)
        assert np.allclose(np.diag(res.corr), 1.0)
    misses = np.array(misses)
    # Standard errors that mean what they say: |z| < 3 always, and about 68 % within 1.
    assert misses.max() < 3.0 and (misses < 1.0).mean() > 0.4


def test_fits_the_shot_impulse_and_duration():
    burst = sf.Burst(impulse=6.8, duration=2.2e-3)
    data = _synthetic(sf.Params(), burst, seed=5, channels=("recoil", "velocity"))
    res = sf.calibrate(data, fit=("impulse", "duration", "C1"), bounds={"duration": (1e-3, 5e-3)},
                       weights={"recoil": 1 / SIGMA["recoil"], "velocity": 1 / SIGMA["velocity"]})
    for n, v in (("impulse", 6.8), ("duration", 2.2e-3), ("C1", 300.0)):
        assert abs(res.values[n] - v) < 4 * res.stderr[n], (n, res.values[n], res.stderr[n])
    assert res.burst.impulse == res.values["impulse"]


def test_unidentifiable_parameter_is_reported():
    # With gravity off, g has no effect at all: a rank-deficient Jacobian.
    data = _synthetic(sf.Params(), channels=("recoil",))
    with pytest.warns(sf.CalibrationWarning, match="cannot identify \\['g'\\]"):
        res = sf.calibrate(data, fit=("K1", "g"), gravity="off")
    assert not res.identifiable and res.stderr["g"] == np.inf and np.isfinite(res.stderr["K1"])
    # A parameter barely seen by the data: delta_p (pitch lever) from recoil alone gets a
    # standard error larger than its true value (0.02 m): the data cannot tell it from 0.
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", sf.CalibrationWarning)
        weak = sf.calibrate(data, fit=("K1", "delta_p"), bounds={"delta_p": (-0.1, 0.1)})
    assert weak.stderr["delta_p"] > abs(sf.Params().delta_p)
    strong = sf.calibrate(_synthetic(sf.Params()), fit=("K1", "delta_p"), bounds={"delta_p": (-0.1, 0.1)})
    assert strong.stderr["delta_p"] < 0.05 * weak.stderr["delta_p"]  # pitch data do pin it down


def test_csv_with_units(tmp_path):
    true = sf.Params(K1=2500.0)
    data = _synthetic(true, seed=2, channels=("recoil", "pitch"))
    path = tmp_path / "m.csv"
    lines = ["t [ms], recoil [mm], pitch (mrad)"]
    lines += [f"{1e3 * t},{1e3 * x},{1e3 * p}" for t, x, p in zip(data["t"], data["recoil"], data["pitch"])]
    path.write_text("\n".join(lines) + "\n")
    a = sf.calibrate(str(path), fit=("K1",))
    b = sf.calibrate(data, fit=("K1",))
    assert a.values["K1"] == pytest.approx(b.values["K1"], rel=1e-6)
    assert main(["fit", str(path), "--fit", "K1", "--json"]) == 0


@pytest.mark.parametrize("data,match", [
    ({"recoil": [1.0]}, "mapping with 't'"),
    ({"t": [0.0, 0.1]}, "no measured channel"),
    ({"t": [0.1, 0.0], "recoil": [0, 0]}, "strictly increasing"),
    ({"t": [0.0, 0.1], "recoil": [0.0]}, "shape of `t`"),
    ({"t": [0.0, 0.1], "accel": [0.0, 1.0]}, "unknown channel"),
    ({"t": [0.0, 0.5], "recoil": [0.0, 0.0]}, None),
])
def test_bad_calibration_data(data, match):
    if match is None:  # measured beyond t_end: an error naming both
        with pytest.raises(sf.InputError, match="beyond t_end"):
            sf.calibrate(data, fit=("K1",), t_end=0.3)
        return
    with pytest.raises(sf.InputError, match=match):
        sf.calibrate(data)


def test_bad_csv(tmp_path):
    p = tmp_path / "x.csv"
    p.write_text("time (s),recoil (mm)\n0,0\n")
    with pytest.raises(sf.InputError, match="column 'time"):
        sf.calibrate(str(p))
    p.write_text("t (h),recoil (mm)\n0,0\n")
    with pytest.raises(sf.InputError, match="unit must be one of"):
        sf.calibrate(str(p))
    assert main(["fit", str(tmp_path / "missing.csv")]) == 2


# ------------------------------------------------------------------ optimisation

def test_optimize_finds_the_zero_climb_lever_arm():
    res = sf.optimize("theta_end", vary={"delta_p": (-0.05, 0.05)}, seed=1, maxiter=40, rtol=1e-10, atol=1e-13)
    root = brentq(lambda d: sf.simulate(sf.Params(delta_p=d), rtol=1e-10, atol=1e-13).theta_end,
                  -0.05, 0.05, xtol=1e-12)
    assert res.values["delta_p"] == pytest.approx(root, abs=1e-6)
    assert res.fun < 1e-8 and res.params.delta_p == res.values["delta_p"]
    assert res.history.size == res.nit and (np.diff(res.history) <= 0).all()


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
    off = 100 * np.tan(b.shot_angles)
    assert res2.fun <= (off.max(axis=1) - off.min(axis=1)).min() + 1e-9


def test_robust_optimum_matches_a_population_grid():
    robust = {"dists": {"C2": "lognormal:rel_sd=0.3", "K1": "normal:rel_sd=0.2"}, "n": 48, "seed": 4}
    res = sf.optimize("theta_end", vary={"delta_p": (-0.05, 0.05)}, robust=robust, seed=1, maxiter=40)
    # Independent: the same population drawn the same way, the mean |theta_end| on a grid.
    from shoulderfire.distributions import from_spec
    from shoulderfire.montecarlo import normalize_seed

    u = np.random.Generator(np.random.PCG64(normalize_seed(4))).random((48, 2))
    base = sf.Params()
    pop = {"C2": from_spec("lognormal:rel_sd=0.3").resolve(base.C2).ppf(u[:, 0]),
           "K1": from_spec("normal:rel_sd=0.2").resolve(base.K1).ppf(u[:, 1])}
    grid = np.linspace(-0.05, 0.05, 201)
    cols = {"delta_p": np.repeat(grid, 48), "C2": np.tile(pop["C2"], grid.size), "K1": np.tile(pop["K1"], grid.size)}
    mean_abs = np.abs(sf.simulate_batch(cols).theta_end).reshape(grid.size, 48).mean(axis=1)
    assert res.fun <= mean_abs.min() + 1e-9
    assert abs(res.values["delta_p"] - grid[mean_abs.argmin()]) <= 0.0006


def test_optimize_errors_and_cli(capsys):
    with pytest.raises(sf.InputError, match="`vary` must map"):
        sf.optimize(vary={})
    with pytest.raises(sf.InputError, match="low < high"):
        sf.optimize(vary={"K1": (3, 1)})
    with pytest.raises(sf.InputError, match="`objective` must be one of"):
        sf.optimize("accuracy", vary={"K1": (1, 2)})
    with pytest.raises(sf.InputError, match="both design variables and population"):
        sf.optimize(vary={"K1": (1000, 3000)}, robust={"dists": {"K1": "normal:rel_sd=0.1"}})
    assert main(["optimize", "--vary", "K1=1000:4000", "--objective", "spread", "--seed", "1",
                 "--maxiter", "10", "--json"]) == 0
    import json

    out = json.loads(capsys.readouterr().out)
    assert out["values"]["K1"] == pytest.approx(4000, rel=1e-3)
    assert main(["optimize", "--vary", "K1=a:b"]) == 2
