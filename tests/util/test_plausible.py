"""Physically absurd inputs are solved as asked, with a warning that names the range
and its basis; the table is the one home of those ranges."""
import math
import warnings

import numpy as np
import pytest

import shoulderfire as sf
from conftest import shoulderfire_cli
from shoulderfire.util import plausible


def test_every_range_is_a_closed_interval_with_a_unit_and_a_basis():
    for name, r in plausible.PLAUSIBLE.items():
        assert r.low <= r.high and r.unit and len(r.basis) > 10, name
    fields = set(sf.SpatialParams.FIELDS) | {"impulse", "duration", "rate_rpm", "barrel_time", "rounds"}
    assert fields <= set(plausible.PLAUSIBLE)
    # The paper's Table 1, its burst and the defaults are plausible (no warning on the defaults).
    for name, value in {**sf.SpatialParams().as_dict(), "impulse": 6.0, "duration": 3e-3, "rate_rpm": 600.0,
                        "barrel_time": 1e-3, "t_end": 0.3}.items():
        if name in plausible.PLAUSIBLE:
            assert plausible.PLAUSIBLE[name].holds(value) or value == 0.0, name


def test_the_defaults_warn_about_nothing():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        sf.simulate()
        sf.simulate_batch({"K1": np.linspace(1500, 2500, 5)}, model="spatial")
        sf.Target()


@pytest.mark.parametrize("make,field", [
    (lambda: sf.Burst(impulse=6000.0), "impulse"),
    (lambda: sf.Params(MA=450.0), "MA"),
    (lambda: sf.Params(K1=2e7), "K1"),
    (lambda: sf.simulate(t_end=300.0), "t_end"),
    (lambda: sf.Target(width=50.0), "width"),
    (lambda: sf.simulate_batch({"C1": [300.0, 3e5]}), "C1"),
    (lambda: sf.simulate(sf.Params(MA=0.6), sf.Burst(impulse=30.0)), "free_recoil_velocity"),
])
def test_an_implausible_value_warns_with_its_range(make, field):
    rng = plausible.PLAUSIBLE[field]
    with pytest.warns(sf.ParameterWarning, match=f"{field} = .* outside the plausible range") as rec:
        make()
    assert any(rng.unit in str(w.message) and "check its unit" in str(w.message) for w in rec)


def test_impulse_typed_in_the_wrong_unit_shows_its_free_recoil():
    with pytest.warns(sf.ParameterWarning) as rec:
        sf.simulate(burst=sf.Burst(impulse=6000.0))
    v = 6000.0 / 4.5
    assert any(f"{v:.4g} m/s" in str(w.message) for w in rec)


def test_an_analysis_warns_once_for_its_design_not_per_batch():
    from shoulderfire.analyses import sensitivity

    with pytest.warns(sf.ParameterWarning) as rec:
        sensitivity.oat(names=["K1"], bounds={"K1": (10.0, 3000.0)}, points=5, progress=False)
    assert sum("K1" in str(w.message) for w in rec) == 1


def test_the_cli_warns_in_one_line_and_still_solves():
    code, out, err = shoulderfire_cli("simulate", "--impulse", "6000")
    assert code == 0 and "climb at the last shot" in out
    warn = [ln for ln in err.splitlines() if "impulse = 6000 N s" in ln]
    assert len(warn) == 1 and warn[0].startswith("shoulderfire: warning:")
    assert math.isfinite(float(out.split("climb at the last shot (shot 3)")[1].split()[0]))
