"""Issue 9's classes of failure, each with tests that failed before the fix:
the interpreter never dies, no silent wrong answers, file outputs, one error
type on one line, forks and interrupts."""
import json
import os
import pickle
import signal
import stat
import subprocess
import sys
import textwrap
import threading
import time

import numpy as np
import pytest

import shoulderfire as sf
from shoulderfire import montecarlo
from shoulderfire._io import write_text
from shoulderfire.calibration import CalibrationWarning, read_csv
from shoulderfire.config import ConfigError

HERE = os.path.dirname(os.path.abspath(__file__))
ENV = {**os.environ, "PYTHONUNBUFFERED": "1"}
# An address-space limit: an allocation that cannot succeed fails at once instead
# of swapping, so an abort on allocation failure would show (exit -6 / 134).
LIMIT = 8 * 2**30


def _limited():
    import resource

    resource.setrlimit(resource.RLIMIT_AS, (LIMIT, LIMIT))


def run_python(code, timeout=120, limit=True):
    return subprocess.run([sys.executable, "-c", textwrap.dedent(code)], capture_output=True, text=True,
                          timeout=timeout, env=ENV, cwd=HERE, preexec_fn=_limited if limit else None)


def run_cli(*args, timeout=120, cwd=HERE):
    return subprocess.run([sys.executable, "-m", "shoulderfire", *args], capture_output=True, text=True,
                          timeout=timeout, env=ENV, cwd=cwd, preexec_fn=_limited)


def assert_one_line_error(proc, code=2):
    assert proc.returncode == code, (proc.returncode, proc.stderr)
    assert "Traceback" not in proc.stderr, proc.stderr
    # Plausibility warnings may come before it (one line each); the error itself is one line.
    lines = [ln for ln in proc.stderr.splitlines() if ln.strip() and not ln.startswith("shoulderfire: warning:")]
    assert len(lines) == 1, proc.stderr
    assert ".shoulderfire-tmp" not in proc.stderr
    return lines[0]


# ------------------------------------------------------------- the interpreter never dies

def test_adversarial_api_in_a_subprocess():
    # Hypothesis over the public API (tests/adversarial_api.py): every input returns a
    # finite, consistent result or raises InputError; an abort would fail this test.
    proc = subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "adversarial_api.py"],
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
    assert grown < 64 + 40, f"{grown:.0f} MB for 64 MB of outputs"  # outputs 8 x 10^6 doubles


# ------------------------------------------------------------- silent wrong answers

def test_a_dataframe_is_read_by_column_name():
    pd = pytest.importorskip("pandas")
    rows = np.tile(sf.Params().to_array(), (3, 1))
    rows[:, sf.Params.FIELDS.index("K1")] = [1500.0, 2000.0, 2500.0]
    frame = pd.DataFrame(rows, columns=sf.Params.FIELDS)
    expected = sf.simulate_batch(rows).theta_end
    shuffled = frame[list(reversed(sf.Params.FIELDS))]
    np.testing.assert_array_equal(sf.simulate_batch(shuffled).theta_end, expected)
    structured = np.rec.fromarrays([frame[c].to_numpy() for c in shuffled.columns], names=list(shuffled.columns))
    np.testing.assert_array_equal(sf.simulate_batch(structured).theta_end, expected)
    with pytest.raises(sf.InputError, match="lacks"):
        sf.simulate_batch(frame.drop(columns=["C2"]))
    with pytest.raises(sf.InputError, match="unknown Params field"):
        sf.simulate_batch(frame.rename(columns={"K1": "k1"}))
    # burst_values may be a frame too.
    bv = pd.DataFrame({"impulse": [5.0, 6.0, 7.0]})
    assert np.isfinite(sf.simulate_batch(frame, burst_values=bv).theta_end).all()


@pytest.mark.parametrize("make", [
    lambda: sf.Burst.tabulated([0.0, 1e-3, 2e-3], [0.0, 1e308, 1e308]),  # impulse overflows
    lambda: sf.Burst.tabulated([0.0, 1e-3, 2e-3], [0.0, 1e308, 1e308], impulse=6.0, duration=2e-3),
    lambda: sf.Burst.tabulated([0.0, 5e-324, 2e-3], [0.0, 5.0, 0.0]),  # knots collapse when normalised
    lambda: sf.Burst(rounds=3, duration=1e-18, barrel_time=0.0),  # pulses below the float spacing
    lambda: sf.Burst(rounds=2, rate_rpm=1e-3, duration=1e-12, barrel_time=0.0),  # second shot at 60000 s
    lambda: sf.Params(theta0=1e20),
    lambda: sf.Params(X0=1e20),
    lambda: sf.Params(L0=-1e20),
    lambda: sf.Params(g=1e20),
])
def test_values_meaningless_in_floating_point_are_errors(make):
    with pytest.raises(sf.InputError):
        make()


@pytest.mark.filterwarnings("ignore::shoulderfire.ParameterWarning")  # an idealised body on purpose
def test_short_but_resolvable_pulses_still_deliver_their_impulse():
    # 1 ns pulses at 0.1 s spacing: resolvable. Free weapon (no springs, dampers,
    # gravity, coupling): momentum after three shots is exactly 3 J.
    p = sf.Params(K1=0.0, K2=0.0, C1=0.0, C2=0.0, g=0.0, delta=0.0, delta_p=0.0)
    b = sf.Burst(rounds=3, duration=1e-9, barrel_time=0.0, impulse=6.0)
    res = sf.simulate(p, b, t_end=0.25, gravity="off", rtol=1e-10, atol=1e-12)
    assert res.success
    assert p.MA * res.xdot[-1] == pytest.approx(-18.0, rel=1e-6)


def test_a_csv_channel_given_twice_is_an_error(tmp_path):
    path = tmp_path / "twice.csv"
    path.write_text("t (ms),recoil (mm),recoil (m)\n0,0,0\n1,1,0.001\n")
    with pytest.raises(sf.InputError, match="second column for 'recoil'"):
        read_csv(str(path))
    path.write_text("t (ms),t (s),recoil (mm)\n0,0,0\n1,0.001,1\n")
    with pytest.raises(sf.InputError, match="second column for 't'"):
        read_csv(str(path))


@pytest.mark.parametrize("value", ["0", "nan", "-100", "inf", "1e300"])
def test_simulate_rejects_a_bad_range(value):
    line = assert_one_line_error(run_cli("simulate", "--range", value))
    assert "range" in line


@pytest.mark.parametrize("rel_sd", [1e-6, 1e-4, 1e-2, 1.0])
@pytest.mark.filterwarnings("ignore::shoulderfire.ParameterWarning")  # implausible on purpose
def test_dispersion_statistics_are_accurate_relative_to_themselves(rel_sd):
    # One round and three: R50, CEP50 and percentile widths against exact values from
    # the kept samples, for spreads from 1e-6 to 1 of the MPI, over several blocks.
    for rounds in (1, 3):
        res = montecarlo.run(burst=sf.Burst(rounds=rounds), dists={"K1": {"dist": "lognormal", "rel_sd": rel_sd}},
                             n=3 * montecarlo.BLOCK + 123, seed=7, keep="all", progress=False, chunk=4096)
        imp = res.summary["impact"]
        offsets = (imp["range_m"] * np.tan(res.outputs["shot_angles"])).ravel()
        mpi = offsets.mean()
        assert imp["mpi"] == pytest.approx(mpi, rel=1e-12)
        exact_r50 = np.quantile(np.abs(offsets - mpi), 0.5, method="lower")
        exact_cep = np.quantile(np.abs(offsets), 0.5, method="lower")
        if rounds == 1:
            assert exact_r50 < 1e-3 * abs(mpi) or rel_sd > 1e-3  # the case that used to fail
        # The stated bound, which itself is a small fraction of the statistic.
        assert abs(imp["r50"] - exact_r50) <= imp["r50_error_bound"] * (1 + 1e-9) + 1e-300
        assert imp["r50_error_bound"] <= 2e-4 * exact_r50
        assert abs(imp["cep50"] - exact_cep) <= imp["cep50_error_bound"] * (1 + 1e-9)
        th = res.outputs["theta_end"]
        for q in (5, 50, 95):
            exact = np.quantile(th, q / 100, method="lower")
            got = res.summary["theta_end"]["percentiles"][q]
            assert abs(got - exact) <= 2e-4 * (abs(exact - th[:montecarlo.BLOCK].mean()) + 1e-300)
        p5, p95 = (np.quantile(th, q, method="lower") for q in (0.05, 0.95))
        got_width = res.summary["theta_end"]["percentiles"][95] - res.summary["theta_end"]["percentiles"][5]
        assert got_width == pytest.approx(p95 - p5, rel=1e-3)


def test_centred_statistics_do_not_depend_on_chunking():
    kw = dict(dists={"K1": "normal:rel_sd=1e-5"}, n=2 * montecarlo.BLOCK + 5, seed=3, progress=False)
    a = montecarlo.run(chunk=1, **kw).summary
    b = montecarlo.run(chunk=10**6, **kw).summary
    assert json.dumps(a, sort_keys=True) == json.dumps(b, sort_keys=True)


# ------------------------------------------------------------- files

def test_write_follows_a_symlink_and_keeps_the_mode(tmp_path):
    target = tmp_path / "real.json"
    target.write_text("old")
    os.chmod(target, 0o600)
    link = tmp_path / "link.json"
    link.symlink_to(target)
    write_text(str(link), "new")
    assert link.is_symlink() and target.read_text() == "new"
    assert stat.S_IMODE(target.stat().st_mode) == 0o600
    assert sorted(p.name for p in tmp_path.iterdir()) == ["link.json", "real.json"]


def test_devices_and_pipes_are_written_directly(tmp_path):
    write_text("/dev/null", "x")
    assert stat.S_ISCHR(os.stat("/dev/null").st_mode)
    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    got = []
    def read():
        with open(fifo) as fh:
            got.append(fh.read())

    reader = threading.Thread(target=read)
    reader.start()
    write_text(str(fifo), "through the pipe")
    reader.join(10)
    assert got == ["through the pipe"] and stat.S_ISFIFO(os.stat(fifo).st_mode)


def test_cli_json_to_stdout_aliases():
    for alias in ("/proc/self/fd/1", "/dev/stdout", "-"):
        proc = run_cli("simulate", "--json", alias)
        assert proc.returncode == 0, proc.stderr
        assert json.loads(proc.stdout[proc.stdout.index("{"):])["status"] == "success"


def test_a_killed_write_leaves_no_temp_file_behind(tmp_path):
    out = tmp_path / "out.json"
    with subprocess.Popen([sys.executable, "-c", textwrap.dedent(f"""
        import time
        from shoulderfire._io import atomic_path
        with atomic_path({str(out)!r}) as tmp:
            open(tmp, "w").write("partial")
            print("writing", flush=True)
            time.sleep(60)
    """)], stdout=subprocess.PIPE, text=True, env=ENV) as child:
        assert child.stdout.readline().strip() == "writing"
        child.send_signal(signal.SIGKILL)
        child.wait(10)
    assert any(p.name.startswith(".out.json") for p in tmp_path.iterdir())  # the killed writer's temp
    write_text(str(out), "done")
    assert [p.name for p in tmp_path.iterdir()] == ["out.json"] and out.read_text() == "done"


def test_an_output_in_a_missing_folder_fails_before_computing(tmp_path):
    for option, name in (("--json", "x.json"), ("--csv", "x.csv"), ("--plot", "x.png")):
        proc = run_cli("montecarlo", "--n", "2000000", option, str(tmp_path / "nodir" / name), timeout=20)
        line = assert_one_line_error(proc)
        assert "does not exist" in line and option in line


# ------------------------------------------------------------- errors: one type, one line

@pytest.mark.parametrize("exc", [sf.InputError("bad K1"), sf.InputTypeError("bad type"),
                                 sf.InputTooLargeError("too big"), sf.SolveError("failed"),
                                 ConfigError("bad file"), CalibrationWarning("unidentifiable")])
def test_every_exception_pickles_with_its_class_and_message(exc):
    back = pickle.loads(pickle.dumps(exc))
    assert type(back) is type(exc) and str(back) == str(exc)


def test_errors_raised_by_the_core_pickle():
    with pytest.raises(sf.InputError) as info:
        sf.Params(K1=-1.0)
    back = pickle.loads(pickle.dumps(info.value))
    assert type(back) is sf.InputError and "K1" in str(back)


_SPREAD_K1 = {"dist": "uniform", "low": -1e4, "high": 1e7}  # one draw in 1000 is a negative stiffness


def _seed_clean_in_block0():
    """A seed whose block 0 holds no negative K1 but block 1 does."""
    dist = montecarlo.from_spec(_SPREAD_K1, "K1").resolve(2000.0)
    for seed in range(1000):
        plan = montecarlo._Plan(params=sf.Params(), burst=sf.Burst(), names=("K1",), dists=(dist,), entropy=seed,
                                spawn_key=(), n=3 * montecarlo.BLOCK, solve_kw=(), threads=None)
        if (plan.block_samples(0) >= 0).all() and (plan.block_samples(1) < 0).any():
            return seed
    raise AssertionError("no such seed")


@pytest.mark.filterwarnings("ignore::shoulderfire.ParameterWarning")  # implausible on purpose
def test_an_input_error_crosses_a_spawn_process_pool_with_the_sample_index():
    import concurrent.futures
    import multiprocessing

    seed = _seed_clean_in_block0()
    with concurrent.futures.ProcessPoolExecutor(1, mp_context=multiprocessing.get_context("spawn")) as pool:
        with pytest.raises(sf.InputError, match=r"row (409[6-9]|4[1-9][0-9]{2}|[5-7][0-9]{3}|8[01][0-9]{2}): `K1`"):
            montecarlo.run(dists={"K1": _SPREAD_K1}, n=3 * montecarlo.BLOCK, seed=seed, progress=False,
                           executor=pool, chunk=montecarlo.BLOCK)


@pytest.mark.parametrize("call,match", [
    (lambda: sf.simulate(max_steps=2**63), "max_steps"),
    (lambda: sf.simulate(max_steps=2.0), "max_steps"),
    (lambda: sf.Params(K1=10**400), "K1"),
    (lambda: sf.Burst(rounds=2**64), "rounds"),
    (lambda: sf.Burst.tabulated(["a", "b"], [0.0, 1.0]), "t"),
    (lambda: sf.Burst(shape="tabulated", table=(["a", "b"], [0.0, 1.0])), "table"),
    (lambda: sf.Burst(shape="tabulated", table=5), "table"),
    (lambda: sf.sensitivity.oat(bounds={"K1": ("a", "b")}), "bounds"),
    (lambda: sf.sensitivity.oat(bounds={"K1": 5}), "bounds"),
    (lambda: sf.simulate_batch({"bogus": [1.0]}), "bogus"),
    (lambda: sf.simulate_batch({"K1": [1.0]}, base=dict), "base"),
    (lambda: sf.simulate_batch({"K1": [1.0]}, burst_values=5), "burst_values"),
    (lambda: sf.simulate_batch({"K1": [1.0]}, threads=2**70), "threads"),
    (lambda: sf.Params.from_array(["x"] * 15), "row"),
    (lambda: sf.optimize(vary={"K1": (-100.0, 10.0)}, maxiter=2), "vary"),
    (lambda: sf.optimize(vary={"K1": ("a", 10.0)}, maxiter=2), "vary"),
    (lambda: montecarlo.run(dists={"K1": "normal:rel_sd=1e308"}, n=10), "sd"),
    (lambda: montecarlo.run(dists={"K1": "uniform:rel=1e308"}, n=10), "overflow"),
    (lambda: sf.simulate().impact_offsets(float("nan")), "range_m"),
    (lambda: sf.sensitivity.oat(objective=["theta_end"]), "objective"),
    (lambda: sf.sensitivity.oat(span=1e305), "span"),
    (lambda: sf.sensitivity.oat(bounds={"K1": (-1e308, 1e308)}), "overflows"),
])
def test_every_bad_input_raises_input_error_naming_it(call, match):
    with pytest.raises(sf.InputError, match=match):
        call()


def test_wrong_types_are_input_errors_and_type_errors():
    with pytest.raises(sf.InputTypeError) as info:
        sf.Params(K1="stiff")
    assert isinstance(info.value, TypeError) and isinstance(info.value, sf.InputError)


def _write(tmp_path, name, data):
    path = tmp_path / name
    (path.write_bytes if isinstance(data, bytes) else path.write_text)(data)
    return str(path)


def test_cli_bad_inputs_end_in_one_line(tmp_path):
    csv_ok = "t (ms),recoil (mm)\n" + "".join(f"{t},{-t}\n" for t in range(1, 20))
    cases = [
        ("simulate", "--config", _write(tmp_path, "latin1.toml", "[params]\nK1 = 2000 # \xe9\n".encode("latin-1"))),
        ("fit", _write(tmp_path, "latin1.csv", "t (ms),recoil (mm)\n1,\xe9\n".encode("latin-1"))),
        ("simulate", "--config", _write(tmp_path, "huge.toml", "# " + "x" * (2 << 20) + "\n")),
        ("simulate", "--config", "/dev/zero"),
        ("simulate", "--config", _write(tmp_path, "deep.toml", "[params]\nK1 = " + "[" * 100000 + "]" * 100000)),
        ("simulate", "--config", _write(tmp_path, "table.toml",
                                        '[burst]\ntable = { t = ["a", "b"], force = [1, 2] }\n')),
        ("simulate", "--config", _write(tmp_path, "names.toml", "[simulate]\nrange_m = \"far\"\n")),
        ("sensitivity", "--config", _write(tmp_path, "names2.toml", "[sensitivity]\nnames = 5\n")),
        ("simulate", "--plot", str(tmp_path / "figure.xyz")),
        ("simulate", "--rounds", str(2**64)),
        ("simulate", "--max-steps", str(2**64)),
        ("simulate", "--threads", str(2**64)),
        ("montecarlo", "--n", str(2**64)),
        ("sensitivity", "--points", str(2**64)),
        ("montecarlo", "--workers", str(2**64)),
        ("montecarlo", "--n", "10", "--scheduler", "not an address"),
        ("montecarlo", "--n", "10", "--dist", "K1=normal:rel_sd=1e308"),
        ("optimize", "--vary", "K1=-100:10", "--maxiter", "2"),
        ("simulate", "--rounds", "1000000000", "--t-end", "1e8", "--rate-rpm", "600"),
    ]
    # Independent processes: run them a few at a time (the suite's slowest test otherwise).
    from concurrent.futures import ThreadPoolExecutor

    with ThreadPoolExecutor(4) as pool:
        for args, proc in zip(cases, pool.map(lambda a: run_cli(*a), cases)):
            assert proc.returncode == 2, (args, proc.stderr)
            assert_one_line_error(proc)
    # A fit whose solves fail is reported as a failed solve (exit 1), not a traceback.
    data = _write(tmp_path, "ok.csv", csv_ok)
    proc = run_cli("fit", data, "--fit", "K1", "--rounds", "1", "--max-steps", "5")
    line = assert_one_line_error(proc, code=1)
    assert "solve failed" in line


def test_an_unreachable_scheduler_fails_fast():
    t0 = time.perf_counter()
    proc = run_cli("montecarlo", "--n", "10", "--scheduler", "tcp://127.0.0.1:9")
    assert_one_line_error(proc)
    assert time.perf_counter() - t0 < 25  # was 30 s of waiting, plus start-up


# ------------------------------------------------------------- forks and interrupts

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


def _interrupt_after(seconds):
    timer = threading.Timer(seconds, os.kill, (os.getpid(), signal.SIGINT))
    timer.start()
    return timer


@pytest.mark.parametrize("call", [
    # One 16,384-row slice of 200-round bursts used to take 7.7 s before Ctrl-C was seen.
    lambda: sf.simulate_batch({"K1": np.full(16384, 2000.0)}, sf.Burst(rounds=200), t_end=20.0),
    # A long single solve (used to be 2.5 s late).
    lambda: sf.simulate(burst=sf.Burst(rounds=200_000), t_end=20_000.0, t_eval=[0.0], max_steps=10**9),
])
@pytest.mark.filterwarnings("ignore::shoulderfire.ParameterWarning")  # implausible on purpose
def test_ctrl_c_is_seen_within_a_fraction_of_a_second(call):
    timer = _interrupt_after(0.3)
    t0 = time.perf_counter()
    with pytest.raises(KeyboardInterrupt):
        call()
    timer.join()
    assert time.perf_counter() - t0 < 1.5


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
