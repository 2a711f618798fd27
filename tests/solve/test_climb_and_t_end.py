"""The climb people mean (each shot's, and the last shot's, at its muzzle exit) and a
t_end that follows the burst."""
import json

import numpy as np
import pytest

import shoulderfire as sf
from conftest import shoulderfire_cli
from reference_model import solve_reference


@pytest.mark.parametrize("burst", [{}, {"rounds": 5}, {"rounds": 10, "rate_rpm": 900.0}, {"rounds": 1}])
def test_default_t_end_is_rounds_times_the_period(burst):
    b = sf.Burst(**burst)
    res = sf.simulate(burst=b)
    assert res.success and res.t_end == pytest.approx(b.rounds * 60.0 / b.rate_rpm)
    assert sf.simulate_batch({"K1": [2000.0]}, b).t_reached[0] == pytest.approx(res.t_end)


def test_the_paper_default_t_end_is_unchanged():
    assert sf.simulate().t_end == 0.3


def test_climb_last_is_the_last_shots_angle_at_its_muzzle_exit_and_does_not_depend_on_t_end():
    # scipy's reference model gives the pitch at the last muzzle exit independently.
    b = sf.Burst(rounds=5)
    exit_time = b.muzzle_exit_times[-1]
    _, sol = solve_reference({}, dense=True, rtol=1e-11, atol=1e-13, rounds=5, t_end=0.5)
    theta = next(s.sol(exit_time)[1] for s in sol if s.t[0] <= exit_time <= s.t[-1])
    climbs = [sf.simulate(burst=b, t_end=t, rtol=1e-10, atol=1e-12).climb_last for t in (0.45, 0.5, 0.7)]
    assert climbs == pytest.approx([theta] * 3, rel=1e-6)
    ends = [sf.simulate(burst=b, t_end=t).theta_end for t in (0.45, 0.5, 0.7)]
    assert max(ends) - min(ends) > 1e-3  # theta_end moves with t_end, the climb does not


def test_climb_last_is_an_output_of_every_analysis_and_the_report():
    batch = sf.simulate_batch({"C2": [30.0, 60.0]})
    np.testing.assert_array_equal(batch.output("climb_last"), batch.shot_angles[:, -1])
    np.testing.assert_allclose(batch.output("impact_last", 200.0), 200.0 * np.tan(batch.launch_angles[:, -1]))
    code, out, _ = shoulderfire_cli("simulate", "--rounds", "5", "--json")
    d = json.loads(out)
    five = sf.simulate(burst=sf.Burst(rounds=5))
    assert code == 0 and d["climb_last_mrad"] == pytest.approx(1e3 * five.climb_last)
    # The last bullet's impact follows its launch direction, as the registry's impact_last does.
    assert d["impact_last_m"] == pytest.approx(100.0 * np.tan(five.launch_angles[-1]), rel=1e-12)
    code, out, _ = shoulderfire_cli("sensitivity", "--objective", "climb_last", "--points", "3", "-q")
    assert code == 0 and "climb_last" in out
    code, out, _ = shoulderfire_cli("montecarlo", "--n", "5000", "--seed", "1", "-q", "--json")
    assert code == 0 and "climb_last" in json.loads(out)["outputs"]
