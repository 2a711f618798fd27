"""Name lists and defaults are written once, in the core, and read by the Python layer;
their values are the paper's and MODEL.md's (checked against the numbers themselves)."""
import math

import pytest

import shoulderfire as sf
from shoulderfire import _core
from shoulderfire.command import options
from shoulderfire.solve import simulation


def test_the_choices_come_from_the_core():
    assert sf.GRAVITY_MODES == tuple(_core.GRAVITY_MODES) == ("compensated", "raw", "off")
    assert sf.METHODS == tuple(_core.METHODS) == ("dopri5", "dop853")
    assert sf.SHAPES == tuple(_core.SHAPES)
    assert tuple(sf.MODELS) == tuple(_core.MODELS) == ("planar", "spatial")
    with pytest.raises(sf.InputError, match="'compensated', 'raw', 'off'"):
        sf.simulate(gravity="none")


def test_the_defaults_come_from_the_core_and_are_table_1():
    d = _core.PARAM_DEFAULTS
    assert sf.SpatialParams().as_dict() == {k: d[k] for k in sf.SpatialParams.FIELDS}
    assert d["K2"] == 0.96 / (math.pi / 180) and d["C2"] == 1.13 / (math.pi / 180)  # bit for bit
    assert (d["MA"], d["MB"], d["K1"], d["C1"], d["X0"]) == (4.5, 7.5, 2000.0, 300.0, 0.205)
    solver = _core.SOLVER_DEFAULTS
    assert {o.key: o.default for o in options.SOLVER if o.key != "t_end"} == \
        {k: solver[k] for k in ("rtol", "atol", "gravity", "max_steps", "method")}
    assert simulation.DEFAULT_MAX_STEPS == solver["max_steps"] == 100_000
    res = sf.simulate()
    assert (res.gravity, res.method) == (solver["gravity"], solver["method"])


def test_the_results_are_built_from_the_core_schema():
    """Every engine output is one schema entry: the core's dict carries exactly the
    schema's columns for each model, and both result objects have each as a documented
    field; the planar results give the yaw outputs as zeros."""
    import dataclasses

    import numpy as np

    from shoulderfire.metrics import schema

    names = {m: {c.name for c in schema.columns(m)} for m in sf.MODELS}
    assert names["spatial"] - names["planar"] == {c.name for c in schema.yaw_only()} == \
        {"psi_end", "peak_yaw", "dissipated_yaw", "shot_angles_h", "launch_angles_h"}
    for model in sf.MODELS:
        b = sf.simulate_batch({"C2": [40.0, 70.0]}, model=model)
        r = sf.simulate(model=model)
        for cls, res in ((sf.BatchResult, b), (sf.SimulationResult, r)):
            fields = {f.name for f in dataclasses.fields(cls)}
            assert set(schema.RESULTS) <= fields, cls
            missing = [c for c in schema.RESULTS if c not in cls.__doc__]
            assert not missing, f"{cls.__name__} does not document {missing}"
            for c in schema.yaw_only():
                if model == "planar":
                    assert not np.any(getattr(res, c.name)), c.name
        opts = _core.SolverOptions(t_end=0.3, rtol=1e-6, atol=1e-9, max_steps=1000, gravity="compensated",
                                   method="dopri5")
        out = _core.simulate_batch(b.param_rows, sf.Burst()._core, None, opts, None, None, 0, model)
        assert set(out) == names[model]
        # Units: the registry's engine outputs take the schema's.
        for name, col in schema.RESULTS.items():
            if name in sf.OUTPUTS:
                assert sf.OUTPUTS[name].unit == col.unit, name
    units = {c.name: c.unit for c in schema.RESULTS.values()}
    assert units["peak_shoulder_force"] == "N" and units["shoulder_impulse"] == "N s"
    assert units["theta_end"] == units["shot_angles"] == "rad" and units["peak_recoil"] == "m"


def test_the_status_codes_and_the_default_end_come_from_the_core():
    """The Python Status enum is the core's list (codes, names, messages); the default
    t_end is the core's rounds x 60 / rate_rpm, for any burst and for per-row rates (the
    slowest row's), checked against the formula written out."""
    core = _core.status_codes()
    assert [(int(s), s.name, s.message) for s in sf.Status] == [tuple(c) for c in core]
    assert [c[1] for c in core] == ["SUCCESS", "MAX_STEPS_REACHED", "STEP_SIZE_UNDERFLOW", "NON_FINITE_STATE",
                                    "CLOSED_LOOP_UNSTABLE"]
    for rounds, rate in [(3, 600.0), (10, 857.0), (1, 750.0), (37, 1e3 / 3)]:
        b = sf.Burst(rounds=rounds, rate_rpm=rate)
        assert simulation.default_t_end(b) == rounds * 60.0 / rate
        assert sf.simulate(burst=b).t[-1] == rounds * 60.0 / rate
    b = sf.Burst(rounds=4)
    assert simulation.default_t_end(b, [600.0, 450.0, float("nan")]) == 4 * 60.0 / 450.0
    assert _core.t_end_after(3, 600.0) == 0.3  # the paper's interval, the core's own default


def test_the_explorer_reads_its_defaults_from_the_same_homes():
    from shoulderfire.explorer.state import CONTROLS_TABLE
    from shoulderfire.inputs.burst import BURST_DEFAULTS

    by_key = {c.key: c for c in CONTROLS_TABLE}
    assert by_key["method"].default == _core.SOLVER_DEFAULTS["method"]
    assert by_key["method"].choices == tuple(_core.METHODS)
    for key in ("rounds", "impulse", "rate_rpm", "barrel_time", "muzzle_velocity", "eta"):
        assert by_key[key].default == BURST_DEFAULTS[key] == _core.BURST_DEFAULTS[key]


def test_the_burst_timing_and_the_shoulder_force_are_the_cores():
    """The Python burst reads its timing from the core, and the results their shoulder
    force: both equal the formulas written out here (k x 60 / rate; K1 (X0 - x) - C1 x_dot)."""
    import numpy as np

    b = sf.Burst(rounds=7, rate_rpm=857.0, barrel_time=0.9e-3)
    period = 60.0 / 857.0
    assert b.period == period
    np.testing.assert_array_equal(b.shot_times, np.arange(7) * period)
    np.testing.assert_array_equal(b.muzzle_exit_times, np.arange(7) * period + 0.9e-3)
    res = sf.simulate(sf.Params(K1=2500.0, C1=250.0))
    np.testing.assert_array_equal(res.shoulder_force, 2500.0 * (0.205 - res.x) - 250.0 * res.xdot)
    batch = sf.simulate_batch({"K1": [1800.0, 2600.0]}, t_eval=np.linspace(0.0, 0.3, 31))
    x, xdot = batch.samples[:, 0], batch.samples[:, 2]
    np.testing.assert_array_equal(batch.shoulder_force, np.array([[1800.0], [2600.0]]) * (0.205 - x) - 300.0 * xdot)
