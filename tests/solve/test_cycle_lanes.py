"""Every solve runs on the lane engine's step control: neither ``simulate`` nor
``simulate_batch``, cycling (the lane walk, rust/solve/cycle_lanes.rs) or at a fixed rate,
calls the scalar reference integrators, whose solves and whose attempt loops
(``rk::Solver``) the core's test hooks count. The walk's rows equal that reference to the bit on any thread
count (tests/rust/cycle_lanes.rs) and a batch row equals its single solve
(test_mechanism.py)."""
import os

import numpy as np
import pytest

import shoulderfire as sf
from shoulderfire.inputs.control import with_control
from shoulderfire.inputs.gas_port import GasPort
from shoulderfire.inputs.path_loads import TYPICAL_LOADS, ShoulderPad

OUNCE = 0.028349523125


def _counter(name="_scalar_cycle_solves"):
    if not hasattr(sf._core, name):
        if os.environ.get("SHOULDERFIRE_EXPECT_WHEEL"):
            pytest.skip("a wheel without the test-hooks feature (as released)")
        pytest.fail('the core was built without its test hooks: MATURIN_PEP517_ARGS="--features test-hooks" '
                    'pip install ".[test]" (the README\'s test command)')
    return getattr(sf._core, name)


GROUPS = {
    "impulse": sf.OperatingGroup(),
    "loads and pad": sf.OperatingGroup(J_c=3.2, loads=TYPICAL_LOADS, pad=ShoulderPad(K_g=2000.0)),
    "port": sf.OperatingGroup(drive="port", port=GasPort(), loads=TYPICAL_LOADS, m_c=14.5 * OUNCE, s_max=0.095,
                              s_feed=0.0805),
    "semi": sf.OperatingGroup(mode="semi", pull_interval=0.15),
}


@pytest.mark.parametrize("model", ["planar", "spatial"])
@pytest.mark.parametrize("name", sorted(GROUPS))
def test_no_cycling_solve_runs_outside_the_lane_walk(model, name):
    solves, integrators = _counter(), _counter("_scalar_integrators")
    before, made = solves(), integrators()
    base = with_control(sf.SpatialParams() if model == "spatial" else sf.Params(), "trained")
    burst = sf.Burst(rounds=4, group=GROUPS[name])
    single = sf.simulate(base, burst=burst, model=model)
    batch = sf.simulate_batch({"K1": base.K1 * np.array([0.7, 1.0, 1.3]), "C2": base.C2 * np.array([1.2, 1.0, 0.8])},
                              base=base, burst=burst, model=model, threads=2)
    assert solves() == before and integrators() == made
    # They cycled: every round fired, at shot times the mechanism chose.
    assert single.cycle.rounds_fired[0] == 4 and (batch.cycle.rounds_fired == 4).all()
    assert np.all(np.diff(batch.cycle.shot_times, axis=1) > 0)
    np.testing.assert_array_equal(batch.shot_angles[1], single.shot_angles)


@pytest.mark.parametrize("model", ["planar", "spatial"])
@pytest.mark.parametrize("control", ["passive", "trained"])
def test_no_fixed_rate_solve_runs_on_the_scalar_integrator(model, control):
    integrators = _counter("_scalar_integrators")
    made = integrators()
    base = sf.SpatialParams() if model == "spatial" else sf.Params()
    base = with_control(base, control) if control != "passive" else base
    single = sf.simulate(base, model=model)
    batch = sf.simulate_batch({"K1": base.K1 * np.array([0.8, 1.0, 1.2])}, base=base, model=model, threads=2)
    assert integrators() == made
    assert single.status == 0 and (batch.status == 0).all()
    np.testing.assert_array_equal(batch.shot_angles[1], single.shot_angles)
