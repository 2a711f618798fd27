"""Profile-likelihood intervals (python/shoulderfire/analyses/profile.py): each end is where
an independent refit, from another start, raises the chi-square by the chi-square(1)
quantile; a near-linear field's profile is its Wald interval; the delay's is not, and is
flagged, carried by the fit's record and refused by a population."""
import warnings

import pytest
from scipy.stats import chi2 as chi2_dist

import shoulderfire as sf
from measured import NOISE, record
from shoulderfire.analyses.calibration import CalibrationWarning
from shoulderfire.analyses.population_admission import fit_flags

CHANNELS = {"recoil": NOISE["recoil"], "pitch": NOISE["pitch"]}
CONTROL_FIT = ["K1", "C1", "K2", "C2", "Kp_theta", "Kd_theta", "tau_c"]


@pytest.fixture(scope="module")
def delayed():
    """A trained shooter whose delay is 0.23 s, fitted with the delay free."""
    truth = sf.Params().with_control("trained").replace(tau_c=0.23)
    data = record(truth, sf.Burst(rounds=5), 0.002, seed=3)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", CalibrationWarning)
        fit = sf.calibrate(data, fit=CONTROL_FIT, params=sf.Params().with_control("trained"),
                           burst=sf.Burst(rounds=5), noise=CHANNELS, progress=False)
    return truth, data, fit


def test_the_delay_is_profiled_by_default_and_its_ends_are_where_the_chi_square_rises_by_the_quantile(delayed):
    truth, data, fit = delayed
    p = fit.profiles["tau_c"]
    lo, hi = p.interval
    assert p.closed == (True, True) and lo < fit.values["tau_c"] < hi and lo <= truth.tau_c <= hi
    q = chi2_dist.ppf(0.95, 1)
    for end in (lo, hi):  # refits from the preset (not the fit's start), the delay held at the end
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", CalibrationWarning)
            again = sf.calibrate(data, fit=CONTROL_FIT[:-1], params=sf.Params().with_control("trained").replace(
                tau_c=end), burst=sf.Burst(rounds=5), noise=CHANNELS, progress=False)
        assert again.quality.chi2 - fit.quality.chi2 == pytest.approx(q, abs=0.6)
    # The rate gain cannot go below 0: the valley ends there, below the best delay, so the
    # profile's low side is much shorter than the Wald interval's, and the fit says so.
    assert p.disagrees and "trust the profile" in fit.report()
    assert fit.to_dict()["profiles"]["tau_c"]["disagrees"] is True
    assert any("Wald interval of tau_c" in f for f in fit_flags(fit.to_dict()))


def test_a_near_linear_field_profiles_to_its_wald_interval():
    """K1 of a passive shooter: the chi-square is close to a parabola in it, so the profile
    and the Wald interval agree (within the 30 % the flag allows, here within 10 %)."""
    data = record(sf.Params(K2=62.0), sf.Burst(rounds=5), 0.001, seed=1)
    fit = sf.calibrate(data, fit=["K1", "C1", "K2", "C2"], burst=sf.Burst(rounds=5), noise=CHANNELS, progress=False,
                       profile=["K1"])
    p = fit.profiles["K1"]
    assert not p.disagrees and list(fit.profiles) == ["K1"]
    for w, e in zip(p.wald, p.interval):
        assert abs(w - p.value) == pytest.approx(abs(e - p.value), rel=0.10)
    with pytest.raises(sf.InputError, match="not a fitted field"):
        fit.profile("tau_c")
    # No delay fitted: no profile by default.
    assert sf.calibrate(data, fit=["K1", "C1", "K2", "C2"], burst=sf.Burst(rounds=5), noise=CHANNELS,
                        progress=False).profiles == {}


def test_a_profile_refits_every_trial_with_its_own_burst():
    """Two trials of one shooter with different bursts (3 and 5 rounds), each with its own
    offset: each refit keeps each trial's burst and refits both offsets, so one standard
    error from the value (K1 is near-linear) raises the chi-square by about 1, and the
    profile is its Wald interval."""
    truth = sf.Params(K2=62.0)
    trials = [record(truth, sf.Burst(rounds=r), 0.001, seed=r) for r in (3, 5)]
    fit = sf.calibrate(trials, fit=["K1", "C1", "K2", "C2"], burst=[sf.Burst(rounds=3), sf.Burst(rounds=5)],
                       noise=CHANNELS, progress=False, profile=["K1"])
    p = fit.profiles["K1"]
    rises = dict(p.points)
    for v in (p.value - p.se, p.value + p.se):
        assert rises[v] == pytest.approx(1.0, abs=0.2)
    assert not p.disagrees and p.interval[0] < p.value < p.interval[1]
