"""Forks and interrupts: a forked child solves, Ctrl-C is seen promptly (issue 9)."""

import numpy as np
import pytest

import shoulderfire as sf
from limits import ctrl_c_after, run_python


def test_a_child_forked_after_a_batch_can_solve():
    proc = run_python("""
        import os, numpy as np, shoulderfire as sf
        rows = {'K1': np.linspace(1000, 3000, 5000)}
        parent = sf.simulate_batch(rows).theta_end
        pid = os.fork()
        if pid == 0:
            ok = np.array_equal(sf.simulate_batch(rows).theta_end, parent)
            os._exit(0 if ok else 3)
        _, status = os.waitpid(pid, 0)
        print(os.waitstatus_to_exitcode(status))
    """, timeout=60, limit=False)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip() == "0"


@pytest.mark.parametrize("call", [
    # One 16,384-row slice of 200-round bursts used to take 7.7 s before Ctrl-C was seen.
    lambda: sf.simulate_batch({"K1": np.full(16384, 2000.0)}, sf.Burst(rounds=200), t_end=20.0),
    # A long single solve (used to be 2.5 s late).
    lambda: sf.simulate(burst=sf.Burst(rounds=200_000), t_end=20_000.0, t_eval=[0.0], max_steps=10**9),
])
@pytest.mark.filterwarnings("ignore::shoulderfire.ParameterWarning")  # implausible on purpose
def test_ctrl_c_is_seen_within_a_fraction_of_a_second(call):
    with ctrl_c_after(0.3) as ctrl_c, pytest.raises(KeyboardInterrupt):
        call()
    assert ctrl_c.held_back() < 1.0 and ctrl_c.seconds_since() < 1.0


def test_tabulated_force_matches_linear_interpolation_at_scale():
    # A 10^5-knot curve evaluated at 60,001 times (was O(times x knots), 12.6 s).
    knots = 100_000
    t = np.linspace(0.0, 3e-3, knots)
    f = 1e3 * (1.0 + np.sin(np.linspace(0.0, 40.0, knots)) ** 2)
    b = sf.Burst.tabulated(t, f, rounds=2)
    times = np.linspace(0.0, 0.2, 60_001)
    got = b.force(times, t_end=0.2)
    # Independent: np.interp of the curve within each shot, zero between pulses
    # (right-continuous: at a pulse's end the force is already the gap's zero).
    expect = np.zeros_like(times)
    for start in b.shot_times:
        inside = (times >= start) & (times < start + 3e-3)
        expect[inside] = np.interp(times[inside] - start, t, f)
    np.testing.assert_allclose(got, expect, rtol=1e-9, atol=1e-9)
