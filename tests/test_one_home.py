"""Name lists and defaults are written once, in the core, and read by the Python layer;
their values are the paper's and MODEL.md's (checked against the numbers themselves)."""
import math

import pytest

import shoulderfire as sf
from shoulderfire import _core, options, simulation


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
