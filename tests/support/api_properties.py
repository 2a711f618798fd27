"""Adversarial property tests over the public API: any input either returns a
finite, consistent result or raises InputError. Run in a subprocess with an
address-space limit by tests/util/test_memory_limits.py, so that an abort of the
interpreter (a failed allocation, a Rust abort) is seen as a failure, not a crash
of the test run. (Not collected on its own: the file name has no test_ prefix.)"""
import math
import os

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import shoulderfire as sf
from shoulderfire.analyses import montecarlo, sensitivity
from shoulderfire.metrics.shot_probability import hit_probability

# Random values are implausible by design; the plausibility warning is tested elsewhere.
pytestmark = pytest.mark.filterwarnings("ignore::shoulderfire.ParameterWarning")

SETTINGS = settings(max_examples=int(os.environ.get("SHOULDERFIRE_HYPOTHESIS_EXAMPLES", "150")), deadline=None,
                    derandomize=os.environ.get("SHOULDERFIRE_HYPOTHESIS_RANDOM") != "1",
                    suppress_health_check=list(HealthCheck))

# Anything a user might pass where a number, array or name is expected.
anything = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.floats(min_value=-1e3, max_value=1e3),
    st.integers(min_value=-2**70, max_value=2**70),
    st.sampled_from([0, 1, 2, 3, 10**9, 10**18, 2**63, -1, 0.5, 1e-300, 1e300, 1e-18, True]),
    st.text(max_size=5), st.none(),
    st.lists(st.floats(allow_nan=True), max_size=4),
    st.sampled_from([np.nan, np.inf, -np.inf, np.float32(3.0), np.int64(2), np.array([1.0, 2.0]), {}, object()]),
)

PARAM_FIELDS = sf.Params.FIELDS
BURST_FIELDS = ("rounds", "rate_rpm", "impulse", "duration", "shape", "barrel_time", "table")
SOLVE_OPTIONS = ("t_end", "rtol", "atol", "gravity", "max_steps", "t_eval")


def _check_single(res):
    if res.success:
        assert np.isfinite(res.y).all() and math.isfinite(res.theta_end)
        assert np.isfinite(res.shot_angles).all() and res.shot_angles.shape == (res.burst.rounds,)
    else:
        assert res.message and math.isnan(res.theta_end)


def _check_batch(out, n):
    assert len(out) == n and out.shot_angles.shape[0] == n
    ok = out.success
    assert np.isfinite(out.theta_end[ok]).all() and np.isfinite(out.shot_angles[ok]).all()
    assert np.isnan(out.theta_end[~ok]).all()


def _expect_input_error(fn):
    """Run fn; a result is returned for checking, an InputError is fine, anything else fails."""
    try:
        return fn()
    except sf.InputError as exc:
        assert str(exc), "an InputError must say what is wrong"
        return None


@SETTINGS
@given(st.sampled_from(PARAM_FIELDS), anything)
def test_params_field(name, value):
    p = _expect_input_error(lambda: sf.Params(**{name: value}))
    if p is not None:
        _check_single(sf.simulate(p, max_steps=20_000))


@SETTINGS
@given(st.sampled_from(BURST_FIELDS), anything)
def test_burst_field(name, value):
    b = _expect_input_error(lambda: sf.Burst(**{name: value}))
    if b is not None:
        t_end = float(b.shot_times[-1] + b.barrel_time) + 0.01 if b.rounds < 1000 else None
        if t_end is not None and t_end < 50:
            res = _expect_input_error(lambda: sf.simulate(burst=b, t_end=t_end, max_steps=20_000))
            if res is not None:
                _check_single(res)


@SETTINGS
@given(st.sampled_from(SOLVE_OPTIONS), anything)
def test_solver_option(name, value):
    res = _expect_input_error(lambda: sf.simulate(**{name: value}))
    if res is not None:
        _check_single(res)


@SETTINGS
@given(st.sampled_from(SOLVE_OPTIONS + ("threads", "base", "burst_values", "row_offset")), anything,
       st.integers(1, 40))
def test_batch_option(name, value, n):
    cols = {"K1": np.linspace(1000, 3000, n)}
    out = _expect_input_error(lambda: sf.simulate_batch(cols, **{name: value}))
    if out is not None:
        _check_batch(out, n)


@SETTINGS
@given(st.sampled_from(PARAM_FIELDS), st.lists(anything, min_size=1, max_size=5))
def test_batch_column(name, values):
    out = _expect_input_error(lambda: sf.simulate_batch({name: values}, max_steps=20_000))
    if out is not None:
        _check_batch(out, len(values))


@SETTINGS
@given(anything, anything)
def test_force_and_breakpoints(t, t_end):
    b = sf.Burst.tabulated([0.0, 1e-3, 3e-3], [0.0, 4e3, 0.0])
    f = _expect_input_error(lambda: b.force(t, t_end))
    if f is not None:
        assert np.isfinite(f).all() and (f >= 0).all()
    bp = _expect_input_error(lambda: b.breakpoints(t_end))
    if bp is not None:
        assert (np.diff(bp) > 0).all()


@SETTINGS
@given(st.sampled_from(["n", "range_m", "chunk", "seed", "keep", "threads"]), anything)
def test_montecarlo_option(name, value):
    kw = {"n": 50, "seed": 1, "progress": False, name: value}
    if name == "n" and isinstance(value, (int, np.integer)) and not isinstance(value, bool) and value > 5000:
        kw["n"] = 5000  # the point is the check, not the run time
    res = _expect_input_error(lambda: montecarlo.run(dists={"K1": "normal:rel_sd=0.1"}, **kw))
    if res is not None:
        assert res.summary["n_ok"] + sum(res.summary["failures"].values()) == res.n


@SETTINGS
@given(st.sampled_from(["span", "points", "range_m", "bounds", "names", "objective"]), anything)
def test_oat_option(name, value):
    kw = {"points": 3, name: value}
    if name == "points" and isinstance(value, (int, np.integer)) and not isinstance(value, bool) and value > 50:
        kw["points"] = 50
    res = _expect_input_error(lambda: sensitivity.oat(**kw))
    if res is not None:
        assert set(res.spread) == set(res.names)


@SETTINGS
@given(st.sampled_from(["normal", "lognormal", "uniform"]), st.sampled_from(["sd", "rel_sd", "rel", "low",
                                                                          "high", "mean"]), anything)
def test_distribution_parameters(kind, key, value):
    res = _expect_input_error(lambda: montecarlo.run(dists={"C1": {"dist": kind, key: value}}, n=20, seed=0,
                                                     progress=False))
    if res is not None:
        assert res.n == 20


@SETTINGS
@given(st.sampled_from(sf.SpatialParams.YAW_FIELDS), anything)
def test_spatial_field(name, value):
    p = _expect_input_error(lambda: sf.SpatialParams(**{name: value}))
    if p is not None:
        res = sf.simulate(p, max_steps=20_000)
        _check_single(res)
        assert res.shot_angles_h.shape == (res.burst.rounds,)


@SETTINGS
@given(st.sampled_from(["width", "height", "shape", "center_h", "center_v", "dispersion_mrad"]), anything,
       st.sampled_from(["rectangle", "ellipse"]), st.floats(min_value=1e-3, max_value=1e6))
def test_target_field(name, value, shape, range_m):
    target = _expect_input_error(lambda: sf.Target(**{"shape": shape, name: value}))
    if target is not None:
        pts = np.array([[0.0, 0.0], [0.3, -0.2], [1e3, 1e3], [np.nan, 0.0]])
        p = hit_probability(target, pts, range_m)
        assert ((p[:3] >= 0) & (p[:3] <= 1)).all() and np.isnan(p[3])


@SETTINGS
@given(st.sampled_from(["bullet_mass_g", "muzzle_velocity", "charge_mass_g", "barrel_length", "gas_velocity_factor",
                        "bullet_mass_gr", "muzzle_velocity_fps", "duration", "cartridge"]), anything)
def test_cartridge_field(name, value):
    kw = {"bullet_mass_g": 4.0, "muzzle_velocity": 915.0, "charge_mass_g": 1.7, "barrel_length": 0.5}
    if name.endswith(("_gr", "_fps")):
        base = name.rsplit("_", 1)[0]
        kw.pop(base + "_g" if base + "_g" in kw else base)
    if name == "cartridge":
        kw = {}
    kw[name] = value
    b = _expect_input_error(lambda: sf.Burst.from_cartridge(**kw))
    if b is not None:
        assert b.impulse > 0 and math.isfinite(b.impulse) and b.barrel_time > 0


@SETTINGS
@given(st.lists(anything, min_size=0, max_size=4), st.lists(anything, min_size=0, max_size=4), anything)
def test_pressure_curve(t, p, d):
    b = _expect_input_error(lambda: sf.Burst.from_pressure(t, p, d))
    if b is not None:
        assert b.impulse > 0 and math.isfinite(b.impulse)
