"""Calibration recovers known parameters within their standard errors and flags
what the data cannot identify."""
import json
import warnings

import numpy as np
import pytest

import shoulderfire as sf
from shoulderfire.command.cli import main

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
        for n in res.names:  # the record starts at the trigger: its fitted offset is 0
            misses.append(abs(res.values[n] - (0.0 if n == "t0" else getattr(true, n))) / res.stderr[n])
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
    out = {}
    for command in ("calibrate", "fit"):  # the command and its alias: one command
        assert main([command, str(path), "--fit", "K1", "--json", str(tmp_path / f"{command}.json")]) == 0
        out[command] = json.loads((tmp_path / f"{command}.json").read_text())
    assert out["fit"] == out["calibrate"] and out["fit"]["shoulderfire"]["command"] == "calibrate"
    assert out["fit"]["values"]["K1"] == pytest.approx(a.values["K1"], rel=1e-6)
    assert "calibrate" in out["fit"]["inputs"]  # its scenario table is the command's own name


@pytest.mark.parametrize("data,match", [
    ({"recoil": [1.0]}, "must hold 't'"),
    ({"t": [0.0, 0.1]}, "no measured channel"),
    ({"t": [0.1, 0.0], "recoil": [0, 0]}, "strictly increasing"),
    ({"t": [0.0, 0.1], "recoil": [0.0]}, "shape of 't'"),
    ({"t": [0.0, 0.1, 0.2], "recoil": [0.0, np.nan, 0.0]}, "'recoil' is nan at index 1"),
    ({"t": [0.0, 0.1], "accel": [0.0, 1.0]}, "unknown channel"),
    ({"t": [0.0, 0.5], "recoil": [0.0, 0.0]}, None),
])
def test_bad_calibration_data(data, match):
    if match is None:  # measured beyond t_end: an error naming both
        with pytest.raises(sf.InputError, match="beyond t_end"):
            sf.calibrate(data, fit=("K1",), t_end=0.3, progress=False)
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
