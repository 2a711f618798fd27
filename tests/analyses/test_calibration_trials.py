"""Calibration of measured trials: the trigger offset, pre-trigger samples, the noise the
user states, and the checks that keep a fit from being confidently wrong."""
import math
import warnings

import numpy as np
import pytest
from scipy import stats

import shoulderfire as sf
from measured import NOISE, record, write_csv
from shoulderfire.analyses.calibration import compare_models
from shoulderfire.analyses.fit_quality import runs_z

CHANNEL_NOISE = {"recoil": NOISE["recoil"], "pitch": NOISE["pitch"]}


def _z(res, truth, t0):
    """(value - truth) / standard error of every fitted value."""
    return {n: (res.values[n] - (t0 if n == "t0" else getattr(truth, n))) / res.stderr[n] for n in res.names}


@pytest.mark.parametrize("case", ["planar", "spatial", "controlled"])
def test_offset_pre_trigger_samples_and_noise_give_every_parameter_within_3_se(case):
    burst = sf.Burst(rounds=5)
    if case == "planar":
        truth, fit, start, chans = sf.Params(K1=2400.0, C1=260.0, K2=70.0, C2=55.0), ("K1", "C1", "K2", "C2"), None, \
            ("recoil", "pitch")
    elif case == "spatial":
        truth = sf.SpatialParams(K1=2400.0, K3=110.0, C3=80.0)
        fit, start, chans = ("K1", "C1", "K2", "C2", "K3", "C3"), sf.SpatialParams(), ("recoil", "pitch", "yaw")
    else:  # a shooter who corrects the aim, with a rate gain the passive preset lacks
        truth = sf.Params(K2=60.0, C2=58.0).with_control("trained", Kd_theta=20.0)
        fit, start, chans = ("K1", "C1", "K2", "C2", "Kp_theta", "Kd_theta"), sf.Params().with_control("trained"), \
            ("recoil", "pitch")
        burst = sf.Burst(rounds=8)
    t0 = 0.0031
    data = record(truth, burst, t0, seed=11, channels=chans, end=0.8 if case == "controlled" else 0.5)
    assert data["t"][0] < 0  # samples before the trigger are accepted, and used
    with warnings.catch_warnings():
        warnings.simplefilter("error", sf.CalibrationWarning)  # a good fit of the right model warns of nothing
        res = sf.calibrate(data, fit=fit, params=start, burst=burst, noise={c: NOISE[c] for c in chans},
                           progress=False)
    z = _z(res, truth, t0)
    assert max(abs(v) for v in z.values()) < 3.0, z
    assert abs(res.values["t0"] - t0) < 1e-4 and res.offsets == {"t0": res.values["t0"]}
    assert res.plausible and not res.quality.rejected and not res.quality.systematic
    assert res.model == ("spatial" if case == "spatial" else "planar")
    assert ("with the aim control" in res.model_label) == (case == "controlled")


def test_an_ignored_offset_biases_the_fit_and_the_checks_say_so():
    truth, burst = sf.Params(K2=70.0), sf.Burst(rounds=5)
    data = record(truth, burst, 0.003, seed=1)
    with pytest.warns(sf.CalibrationWarning, match="recoil: systematic residuals"):
        wrong = sf.calibrate(data, burst=burst, noise=CHANNEL_NOISE, t0=0.0, progress=False)
    assert not wrong.plausible and wrong.quality.rejected and "t0" not in wrong.names
    right = sf.calibrate(data, burst=burst, noise=CHANNEL_NOISE, progress=False)
    assert abs(right.values["t0"] - 0.003) < 1e-4 and right.plausible


def test_the_chi_square_is_the_residuals_against_the_stated_noise():
    truth, burst = sf.Params(), sf.Burst(rounds=3)
    data = record(truth, burst, 0.002, seed=4)
    res = sf.calibrate(data, burst=burst, noise=CHANNEL_NOISE, progress=False)
    # Recomputed from the result's own series, independently of the fit's bookkeeping.
    chi2 = sum(float(np.sum(((res.fitted[c] - data[c]) / CHANNEL_NOISE[c]) ** 2)) for c in CHANNEL_NOISE)
    dof = 2 * data["t"].size - len(res.names)
    assert res.quality.chi2 == pytest.approx(chi2, rel=1e-9) and res.quality.dof == dof
    assert res.quality.p_value == pytest.approx(stats.chi2.sf(chi2, dof), rel=1e-9)
    # The stated noise sets the standard errors: doubling it doubles them.
    loose = sf.calibrate(data, burst=burst, noise={c: 2 * v for c, v in CHANNEL_NOISE.items()}, progress=False)
    assert loose.stderr["K1"] == pytest.approx(2 * res.stderr["K1"], rel=0.02)
    # Without a stated noise the chi-square cannot be tested, and the report says so.
    bare = sf.calibrate(data, burst=burst, progress=False)
    assert bare.quality.p_value is None and "not testable without the sensors' noise" in bare.report()


def test_runs_test_against_its_closed_form():
    # ++--+-: 3 positive, 3 negative, 4 runs; E = 1 + 2*3*3/6 = 4, so z = 0.
    assert runs_z(np.array([1.0, 2.0, -1.0, -1.0, 1.0, -1.0])) == pytest.approx(0.0, abs=1e-12)
    # Alternating signs: the most runs; n = 10 (5+5): E = 6, var = 2*25*(50-10)/(100*9) = 20/9.
    assert runs_z(np.tile([1.0, -1.0], 5)) == pytest.approx((10 - 6) / math.sqrt(20 / 9), rel=1e-12)
    # A drift: one run of each sign.
    assert runs_z(np.r_[np.ones(50), -np.ones(50)]) < -9


def test_a_controlled_shooter_fitted_passive_is_flagged_and_the_comparison_picks_the_control():
    truth = sf.Params(K2=60.0, C2=58.0).with_control("trained")
    burst = sf.Burst(rounds=8)
    data = record(truth, burst, 0.0025, seed=2, end=0.8)
    with pytest.warns(sf.CalibrationWarning, match="pitch: systematic residuals") as caught:
        passive = sf.calibrate(data, burst=burst, noise=CHANNEL_NOISE, progress=False)
    assert "--control trained" in str(caught[0].message)
    assert not passive.plausible and "pitch" in passive.quality.systematic and passive.quality.rejected
    assert abs(passive.values["K2"] - 60.0) > 10 * passive.stderr["K2"]  # confidently wrong, but no longer silent
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", sf.CalibrationWarning)  # Kd_theta (truth 0) ends on its bound
        active = sf.calibrate(data, fit=("K1", "C1", "K2", "C2", "Kp_theta", "Kd_theta"),
                              params=sf.Params().with_control("trained"), burst=burst, noise=CHANNEL_NOISE,
                              progress=False)
    assert active.at_bound == {"Kd_theta": "low"} and "at its low bound" in active.report()
    pairs = {frozenset((a, b)): r for a, b, r in active.correlated}
    assert pairs[frozenset(("K2", "Kp_theta"))] < -0.95 and "K2-Kp_theta" in active.report()
    cmp = compare_models({"passive": passive, "trained": active})
    assert cmp.preferred == "trained"
    (small, large, stat, df, p), = cmp.lr
    assert (small, large, df) == ("passive", "trained", 2)
    assert stat == pytest.approx(passive.quality.chi2 - active.quality.chi2, rel=1e-12) and p < 1e-100
    assert cmp.bic["trained"] == pytest.approx(active.quality.chi2 + 7 * math.log(2 * data["t"].size), rel=1e-12)


def test_default_bounds_stay_in_the_plausible_range_and_a_bound_is_flagged():
    from shoulderfire.analyses.fit_problem import default_bounds

    assert default_bounds("K2", 55.0) == (5.5, 5500.0)  # not 0.55: the per-degree slip's value
    assert default_bounds("Kp_theta", 0.0) == (0.0, 1e4)  # a gain that may be off
    with pytest.raises(sf.InputError, match="--bound Tmax_theta=LOW:HIGH"):
        default_bounds("Tmax_theta", math.inf)
    truth, burst = sf.Params(K1=2600.0), sf.Burst(rounds=3)
    data = record(truth, burst, 0.0, seed=3)
    with warnings.catch_warnings():
        warnings.simplefilter("error", sf.ParameterWarning)  # no per-degree advice from inside the search
        with pytest.warns(sf.CalibrationWarning) as caught:
            res = sf.calibrate(data, burst=burst, noise=CHANNEL_NOISE, bounds={"K1": (1000.0, 2000.0)},
                               progress=False)
    assert any("K1 (at its high bound)" in str(w.message) for w in caught)
    assert res.at_bound == {"K1": "high"} and res.rows()[0]["at_bound"] == "high" and res.values["K1"] == 2000.0


def test_several_trials_fit_jointly_with_an_offset_each():
    truth, burst = sf.Params(K1=2300.0, K2=65.0), sf.Burst(rounds=4)
    offsets = (0.0012, 0.0036, -0.0008)
    trials = [record(truth, burst, t0, seed=20 + i) for i, t0 in enumerate(offsets)]
    joint = sf.calibrate(trials, burst=burst, noise=CHANNEL_NOISE, progress=False)
    assert joint.names[-3:] == ("t0_1", "t0_2", "t0_3") and len(joint.trials) == 3
    for i, t0 in enumerate(offsets):
        assert abs(joint.values[f"t0_{i + 1}"] - t0) < 1e-4
    for n in ("K1", "C1", "K2", "C2"):
        assert abs(joint.values[n] - getattr(truth, n)) < 3 * joint.stderr[n]
    one = sf.calibrate(trials[0], burst=burst, noise=CHANNEL_NOISE, progress=False)
    # Three trials' worth of data: standard errors near 1/sqrt(3) of one trial's.
    assert joint.stderr["K1"] == pytest.approx(one.stderr["K1"] / math.sqrt(3), rel=0.25)
    with pytest.raises(sf.InputError, match="2 offsets for 3 trials"):
        sf.calibrate(trials, burst=burst, t0=[0.0, 0.0], progress=False)


def test_the_fit_band_comes_from_the_covariance_and_covers_the_truth():
    truth, burst = sf.Params(), sf.Burst(rounds=3)
    covered, ratios = 0, []
    for seed in range(10):
        res = sf.calibrate(record(truth, burst, 0.002, seed=seed), burst=burst, noise=CHANNEL_NOISE, progress=False)
        band = res.predict("climb_last", n=300, level=0.9, seed=seed)
        true_climb = sf.simulate(truth, burst).climb_last
        covered += band.low <= true_climb <= band.high
        # The delta method, independently: var = g^T C g with g by central differences.
        names = [n for n in res.names if n != "t0"]
        g = []
        for n in names:
            h = 1e-4 * abs(res.values[n])
            up = sf.simulate(res.params.replace(**{n: res.values[n] + h}), burst).climb_last
            dn = sf.simulate(res.params.replace(**{n: res.values[n] - h}), burst).climb_last
            g.append((up - dn) / (2 * h))
        idx = [res.names.index(n) for n in names]
        sd = math.sqrt(np.array(g) @ res.cov[np.ix_(idx, idx)] @ np.array(g))
        ratios.append((band.high - band.low) / (2 * 1.6449 * sd))
    assert covered >= 7  # 90 % bands: P(7 or more of 10) = 0.99
    assert np.median(ratios) == pytest.approx(1.0, abs=0.15)


def test_bad_records_are_refused_by_row_and_the_units_all_at_once(tmp_path):
    path = write_csv(tmp_path / "r.csv", {"t": np.array([0.0, 1e-3, 2e-3]), "recoil": np.array([0.0, np.nan, 0.0])})
    with pytest.raises(sf.InputError, match="'recoil' is nan at line 3"):
        sf.calibrate(str(path), progress=False)
    with pytest.raises(sf.InputError, match="at index 2"):
        sf.calibrate({"t": [0.0, 0.1, 0.1], "recoil": [0.0, 0.0, 0.0]}, progress=False)
    with pytest.raises(sf.InputError, match="noise` gives no sd for the measured channel\\(s\\) \\['pitch'\\]"):
        sf.calibrate(record(sf.Params(), sf.Burst(rounds=1), 0.0, 1), noise={"recoil": 1e-4}, progress=False)
    with pytest.raises(sf.InputError, match="not both"):
        sf.calibrate({"t": [0.0, 0.1], "recoil": [0.0, 0.0]}, noise={"recoil": 1e-4}, weights={"recoil": 1.0})
