"""One error type, one line: exceptions pickle, cross process pools, name the input (issue 9)."""
import pickle
import time

import pytest

import shoulderfire as sf
from limits import assert_one_line_error, run_cli
from shoulderfire.analyses import montecarlo, sensitivity
from shoulderfire.analyses.calibration import CalibrationWarning
from shoulderfire.command.config import ConfigError
from shoulderfire.inputs.population import Independent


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
    pop = Independent({"K1": _SPREAD_K1}).resolve({"K1": 2000.0})
    for seed in range(1000):
        plan = montecarlo._Plan(params=sf.Params(), burst=sf.Burst(), names=("K1",), population=pop, entropy=seed,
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
    (lambda: sensitivity.oat(bounds={"K1": ("a", "b")}), "bounds"),
    (lambda: sensitivity.oat(bounds={"K1": 5}), "bounds"),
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
    (lambda: sensitivity.oat(objective=["theta_end"]), "objective"),
    (lambda: sensitivity.oat(span=1e305), "span"),
    (lambda: sensitivity.oat(bounds={"K1": (-1e308, 1e308)}), "overflows"),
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
