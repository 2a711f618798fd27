"""The output registry: one definition per output, used by every analysis."""
import numpy as np
import pytest

import shoulderfire as sf
from shoulderfire import optimization, plotting, sensitivity


@pytest.fixture(scope="module")
def batch():
    return sf.simulate_batch({"K1": np.linspace(1500, 2500, 5), "C2": np.linspace(40, 90, 5)})


def _independent(name, b, r):
    """Each output written out again from the batch's arrays."""
    a = b.shot_angles
    return {
        "theta_end": b.theta_end, "peak_pitch": b.peak_pitch, "peak_recoil": b.peak_recoil,
        "shot_mean": a.mean(axis=1), "shot_spread": a.max(axis=1) - a.min(axis=1),
        "shot_sd": a.std(axis=1, ddof=1),
        "burst_spread": r * np.tan(a).max(axis=1) - r * np.tan(a).min(axis=1),
        "impact": np.mean(np.abs(r * np.tan(a)), axis=1),
    }[name]


@pytest.mark.parametrize("name", sorted(sf.OUTPUTS))
def test_every_output_equals_its_definition(batch, name):
    for r in (50.0, 300.0):
        np.testing.assert_allclose(batch.output(name, r), _independent(name, batch, r), rtol=1e-13, atol=0)
    out = sf.OUTPUTS[name]
    assert out.unit in ("rad", "m") and out.is_angle == (out.unit == "rad")
    assert plotting._objective_display(name) == (out.label, out.display_unit, out.display_scale)


@pytest.mark.parametrize("name", sorted(sf.OUTPUTS))
def test_every_output_is_an_analysis_objective(name):
    res = sensitivity.oat(names=("K1",), points=3, objective=name, range_m=200.0)
    # The spread is R (max tan - min tan) for angles, max - min otherwise.
    y = res.curves["K1"]
    expected = 200.0 * (np.tan(y).max() - np.tan(y).min()) if sf.OUTPUTS[name].is_angle else y.max() - y.min()
    assert res.spread["K1"] == pytest.approx(expected, rel=1e-12)
    fn, unit = optimization.objective_function(name)
    assert unit == sf.OUTPUTS[name].unit


def test_range_reaches_global_analyses():
    kw = dict(names=("K1", "C2"), n=64, seed=3, objective="burst_spread")
    near, far = sensitivity.sobol(range_m=100.0, keep=True, **kw), sensitivity.sobol(range_m=200.0, keep=True, **kw)
    np.testing.assert_allclose(far.outputs, 2.0 * near.outputs, rtol=1e-12)  # offsets are linear in R
    assert sf.OUTPUTS["theta_end"].signed and not sf.OUTPUTS["peak_recoil"].signed
    with pytest.raises(sf.InputError, match="objective"):
        sensitivity.oat(objective="nope")
