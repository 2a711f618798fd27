"""The interpreter never dies: impossible sizes, bounded threads and memory (issue 9)."""
import os
import subprocess
import sys

import numpy as np
import pytest

import shoulderfire as sf
from limits import ENV, HERE, _limited, assert_one_line_error, run_cli, run_python


def test_api_properties_in_a_subprocess():
    # Hypothesis over the public API (tests/support/api_properties.py): every input returns a
    # finite, consistent result or raises InputError; an abort would fail this test.
    proc = subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "api_properties.py"],
                          capture_output=True, text=True, timeout=600, env=ENV, cwd=HERE, preexec_fn=_limited)
    assert proc.returncode == 0, proc.stdout[-4000:] + proc.stderr[-2000:]
    assert " passed" in proc.stdout


@pytest.mark.parametrize("code,error", [
    # Invalid: 1000 rows, a billion rounds, t_end too short (was: 8 TB allocated before the check).
    ("sf.simulate_batch({'K1': np.full(1000, 2000.0)}, sf.Burst(rounds=10**9), t_end=0.3)", "InputError"),
    # Invalid t_eval with huge outputs (was: 320 GB allocated before the check).
    ("sf.simulate_batch({'K1': np.full(100_000, 2000.0)}, t_eval=np.linspace(0, -1, 100_000))", "InputError"),
    # Valid but too large to allocate: InputTooLargeError (a MemoryError too).
    ("sf.simulate_batch({'K1': np.full(100_000, 2000.0)}, t_eval=np.linspace(0, 0.3, 100_000))",
     "InputTooLargeError"),
    ("sf.simulate(burst=sf.Burst(rounds=10**12, rate_rpm=6e5, duration=5e-5, barrel_time=1e-5), t_end=2e8)",
     "InputTooLargeError"),
    ("sf.Burst(rounds=10**12, rate_rpm=6e5, duration=5e-5, barrel_time=1e-5).breakpoints(2e8)", "InputTooLargeError"),
])
def test_impossible_sizes_raise_instead_of_aborting(code, error):
    proc = run_python(f"""
        import numpy as np, shoulderfire as sf
        try:
            {code}
        except sf.InputError as exc:
            print(type(exc).__name__, isinstance(exc, MemoryError), exc)
    """)
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert proc.stdout.startswith(error), proc.stdout
    if error == "InputTooLargeError":
        assert " True " in proc.stdout  # also a MemoryError


def test_cli_with_a_billion_rounds_is_one_line():
    # t_end follows the burst, so the outputs' size is what stops it, before any work.
    line = assert_one_line_error(run_cli("sensitivity", "--rounds", "1000000000"))
    assert "out of memory" in line and "shot_angles" in line


def test_threads_are_bounded_and_pools_reused():
    with pytest.raises(sf.InputError, match="threads"):
        sf.simulate_batch({"K1": [2000.0]}, threads=10**6)
    with pytest.raises(sf.InputError, match="threads"):
        sf.simulate_batch({"K1": [2000.0]}, threads=sf._core.MAX_THREADS + 1)

    def n_threads():
        return len(os.listdir("/proc/self/task"))

    rows = {"K1": np.linspace(1500, 2500, 600)}
    sf.simulate_batch(rows, threads=7)
    after_first = n_threads()
    for _ in range(5):
        sf.simulate_batch(rows, threads=7)
    assert n_threads() == after_first  # the 7-thread pool was reused, not rebuilt


def test_memory_scales_with_the_work_not_the_burst_length():
    # 8 rows of a 10^6-round burst stopped after 2000 steps: the lanes must not hold
    # the burst's 2 x 10^6 segments each (was ~1 GB for 16 rows).
    proc = run_python("""
        import numpy as np, shoulderfire as sf
        def hwm():
            for line in open('/proc/self/status'):
                if line.startswith('VmHWM'):
                    return int(line.split()[1]) / 1024
        sf.simulate_batch({'K1': [2000.0] * 8}, max_steps=100)  # warm up the pool
        before = hwm()
        b = sf.Burst(rounds=10**6)
        out = sf.simulate_batch({'K1': np.full(8, 2000.0)}, b, t_end=1e5 + 1, max_steps=2000)
        assert (out.status == sf.Status.MAX_STEPS_REACHED).all()
        print(hwm() - before)
    """)
    assert proc.returncode == 0, proc.stderr
    grown = float(proc.stdout)
    # The outputs: the core's 8 x 10^6 x 2 doubles (bore and launch angles, 128 MB) and,
    # while they are exported, their two columns (2 x 64 MB).
    assert grown < 256 + 40, f"{grown:.0f} MB for 128 MB of outputs"
