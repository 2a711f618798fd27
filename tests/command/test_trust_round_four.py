"""Trust, round four (issue 34): answers that came back as success and were not, messages
and streams, and provenance that replays, each through the real entry points (the API
and the command line as a user runs it)."""
import json
import math
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest
from scipy.integrate import quad

import shoulderfire as sf
from conftest import error_line, shoulderfire_cli
from shoulderfire.command.cli import main

# ------------------------------------------------------------------ silent successes


@pytest.mark.parametrize("kw,field", [({"rtol": 1e3}, "rtol"), ({"rtol": 0.2}, "rtol"), ({"atol": 1e300}, "atol"),
                                      ({"atol": 0.01}, "atol")])
def test_tolerances_that_cannot_give_an_answer_are_refused(kw, field):
    with pytest.raises(sf.InputError) as info:
        sf.simulate(**kw)
    assert info.value.field == field
    with pytest.raises(sf.InputError):
        sf.simulate_batch({"K1": [2000.0]}, **kw)


def test_the_loosest_tolerances_allowed_still_solve():
    loose = sf.simulate(rtol=0.1, atol=1e-3)
    tight = sf.simulate(rtol=1e-10, atol=1e-13)
    assert loose.success and abs(loose.theta_end - tight.theta_end) < 0.5 * abs(tight.theta_end)


def test_the_cli_refuses_a_huge_atol():
    code, _, err = shoulderfire_cli("simulate", "--atol", "1e300")
    assert code == 2 and "atol" in error_line(err)


def test_a_yaw_only_input_is_refused_in_the_planar_model():
    with pytest.raises(sf.InputError) as info:
        sf.simulate(sf.Params(), sf.Burst(kappa_h=0.3))
    assert info.value.field == "kappa_h" and "spatial" in str(info.value)
    with pytest.raises(sf.InputError):
        sf.simulate_batch({"K1": [2000.0, 2100.0]}, sf.Burst(), burst_values={"kappa_h": [0.0, 0.1]})
    assert sf.simulate(sf.SpatialParams(), sf.Burst(kappa_h=0.3)).success
    code, _, err = shoulderfire_cli("simulate", "--kappa-h", "0.3")
    assert code == 2 and "kappa_h" in error_line(err) and "--model spatial" in error_line(err)


@pytest.mark.parametrize("flag", ["--tau-c", "--Tmax-theta"])
def test_a_control_field_without_gains_is_refused(flag):
    code, _, err = shoulderfire_cli("simulate", flag, "0.08")
    assert code == 2 and flag in error_line(err) and "--control" in error_line(err)
    code, out, err = shoulderfire_cli("simulate", flag, "0.08", "--control", "trained")
    assert code == 0, err


def test_free_recoil_takes_the_brakes_share_off():
    """A half-sine of impulse J over tau: the jet's share after the barrel time t_b is
    J (1 + cos(pi t_b / tau)) / 2 (scipy's quad of the pulse checks it too)."""
    b = sf.Burst().with_device("three-port-brake")
    jet = quad(lambda t: b.impulse * math.pi / (2 * b.duration) * math.sin(math.pi * t / b.duration),
               b.barrel_time, b.duration)[0]
    assert jet == pytest.approx(b.impulse * (1 + math.cos(math.pi * b.barrel_time / b.duration)) / 2, rel=1e-12)
    assert b.jet_impulse == pytest.approx(jet, rel=1e-12)
    axial = b.impulse - b.eta * jet
    res = sf.simulate(sf.Params(), b)
    assert res.free_recoil_velocity == pytest.approx(axial / 4.5, rel=1e-12)
    assert res.free_recoil_energy == pytest.approx(axial ** 2 / (2 * 4.5), rel=1e-12)
    batch = sf.simulate_batch({"K1": [2000.0, 2000.0]}, b, burst_values={"eta": [0.0, b.eta]})
    np.testing.assert_allclose(batch.free_recoil_velocity, [b.impulse / 4.5, axial / 4.5], rtol=1e-12)
    # A cartridge's jet is the rest of its impulse after the in-bore part.
    c = sf.Burst.from_cartridge(cartridge="5.56x45-M855")
    assert c.jet_impulse == pytest.approx(c.impulse - c.bore_impulse, rel=1e-12)
    assert "along the bore" in res.report()


def test_the_largest_climb_is_read_beside_the_last():
    """The novice's slow loop peaks before the last shot: climb_max, from the shots'
    angles at their muzzle exits sampled by dense output, is above climb_last."""
    p = sf.Params().with_control("novice")
    burst = sf.Burst(rounds=10)
    res = sf.simulate(p, burst)
    dense = sf.simulate(p, burst, t_eval=burst.muzzle_exit_times)
    angles = dense.theta - p.theta0
    k = int(np.argmax(np.abs(angles)))
    assert res.climb_max == pytest.approx(angles[k], rel=1e-7) and k < burst.rounds - 1
    assert res.climb_max > res.climb_last
    assert res.shot_spread == pytest.approx(angles.max() - angles.min(), rel=1e-7)
    d = res.to_dict()
    assert d["climb_max_mrad"] == 1e3 * res.climb_max and "largest climb" in res.report()
    batch = sf.simulate_batch([p, p], burst)
    np.testing.assert_array_equal(batch.output("climb_max"), [res.climb_max] * 2)


def test_slow_muzzle_velocities_are_refused():
    for v in (0.001, 10.0, 49.0):
        with pytest.raises(sf.InputError) as info:
            sf.Burst(muzzle_velocity=v)
        assert info.value.field == "muzzle_velocity"
    with pytest.warns(sf.ParameterWarning, match="muzzle_velocity"):  # allowed, and implausible
        assert sf.Burst(muzzle_velocity=50.0).muzzle_velocity == 50.0


def test_zero_ranges_keep_to_where_the_zero_is_solved():
    pytest.importorskip("py_ballisticcalc")
    from shoulderfire.inputs.flight import MIN_ZERO_RANGE, Flight

    for z in (0.01, 0.5, 1.0):
        with pytest.raises(sf.InputError):
            Flight(zero_range=z)
    for z, sight in ((MIN_ZERO_RANGE, 0.3), (MIN_ZERO_RANGE, 0.065), (25.0, 0.065)):
        table = Flight(zero_range=z, sight_height=sight).table([z], 915.0)
        assert abs(table.drop[0]) < 2e-6  # m: the zero's own definition, the nominal shot on the aim point
    code, _, err = shoulderfire_cli("range-card", "--zero-range", "0.5", "-q")
    assert code == 2 and "zero_range" in error_line(err)


def test_a_range_grid_is_sized_before_any_work():
    from shoulderfire.inputs.flight import MAX_RANGES, check_ranges

    t0 = time.perf_counter()
    for spec in ("1:3000:0.001", np.arange(1.0, 3000.0, 0.01)):
        with pytest.raises(sf.InputError) as info:
            check_ranges(spec)
        assert info.value.field == "ranges" and f"{MAX_RANGES:,}" in str(info.value)
    assert time.perf_counter() - t0 < 1.0


# ------------------------------------------------------------------ messages and streams


@pytest.mark.parametrize("value", ["abc", "inf", "-5", "nan"])
def test_a_bad_memory_limit_is_a_named_usage_error(monkeypatch, value):
    monkeypatch.setenv("SHOULDERFIRE_MEMORY_LIMIT", value)
    code, _, err = shoulderfire_cli("simulate")
    assert code == 2 and "SHOULDERFIRE_MEMORY_LIMIT" in error_line(err)


def test_with_stderr_closed_the_json_stays_json():
    proc = subprocess.run([sys.executable, "-c", "import sys; sys.stderr.close(); sys.stderr = None; "
                           "from shoulderfire.command.cli import main; "
                           "sys.exit(main(['simulate', '--K1', '2e5', '--json']))"],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0
    assert json.loads(proc.stdout)["params"]["K1"] == 2e5


def test_a_bare_type_error_is_an_internal_error_not_bad_input(monkeypatch, capsys):
    from shoulderfire.command import cli

    def broken(args):
        raise TypeError("unsupported operand")

    monkeypatch.setitem(cli.COMMAND_FUNCTIONS, "simulate", broken)
    parser_cmds = cli.build_parser()
    monkeypatch.setattr(cli, "build_parser", lambda: parser_cmds)
    for p in parser_cmds.commands.values():
        if p.get_default("func") is not None and p.prog.endswith("simulate"):
            p.set_defaults(func=broken)
    assert main(["simulate"]) == 3
    assert "internal error" in capsys.readouterr().err


def test_a_usage_error_is_an_input_error():
    from shoulderfire.command.cli import UsageError

    assert issubclass(UsageError, sf.InputError)


def test_install_hints_name_this_installation(monkeypatch):
    from shoulderfire.util import extras

    extras._source.cache_clear()
    hint = extras.install_hint("ballistics")
    import importlib.metadata as md

    text = md.distribution("shoulderfire").read_text("direct_url.json")
    if text:  # installed from a checkout or a wheel file: its path, which pip takes as it is
        from urllib.parse import unquote, urlparse

        assert hint == f'pip install "{unquote(urlparse(json.loads(text)["url"]).path)}[ballistics]"'
    else:
        assert hint == 'pip install "shoulderfire[ballistics]"'


# ------------------------------------------------------------------ provenance


@pytest.fixture
def cases(tmp_path):
    (tmp_path / "a.toml").write_text("[params]\nK1 = 2500.0\n")
    (tmp_path / "b.toml").write_text("[params]\nK1 = -3.0\n")
    (tmp_path / "c.toml").write_text("[params]\nC2 = 40.0\n")
    (tmp_path / "d.toml").write_text("[params]\nC2 = 40.0\n[compare]\nn = 7\n")
    return tmp_path


def test_compare_records_one_seed_and_replays_from_its_result(cases):
    first, again = cases / "r1.json", cases / "r2.json"
    code, _, err = shoulderfire_cli("compare", cases / "a.toml", cases / "c.toml", "--n", "64", "--json", first, "-q")
    assert code == 0, err
    r1 = json.loads(first.read_text())
    seeds = {c["compare"]["seed"] for c in r1["inputs_of_cases"]}
    assert len(seeds) == 1 and r1["case_names"] == ["a", "c"]
    code, _, err = shoulderfire_cli("compare", "--config", first, "--json", again, "-q")
    assert code == 0, err
    r2 = json.loads(again.read_text())
    assert r2["rows"] == r1["rows"] and r2["inputs_of_cases"] == r1["inputs_of_cases"]


def test_compare_names_the_file_of_a_bad_value_and_refuses_a_later_compare_table(cases):
    code, _, err = shoulderfire_cli("compare", cases / "a.toml", cases / "b.toml", cases / "c.toml")
    assert code == 2 and "b.toml" in error_line(err) and "K1" in error_line(err)
    code, _, err = shoulderfire_cli("compare", cases / "a.toml", cases / "d.toml")
    assert code == 2 and "d.toml" in error_line(err) and "[compare]" in error_line(err)


@pytest.mark.parametrize("sig", ["SIGTERM", "SIGHUP"])
def test_a_terminated_parquet_stream_leaves_no_file(tmp_path, sig):
    pytest.importorskip("pyarrow")
    out = tmp_path / "pop.parquet"
    with subprocess.Popen([sys.executable, "-m", "shoulderfire", "montecarlo", "--n", "5000000", "--parquet",
                           str(out), "-q"], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True) as proc:
        deadline = time.monotonic() + 60
        while not any(p.name.startswith(".pop.parquet") for p in tmp_path.iterdir()):
            assert time.monotonic() < deadline and proc.poll() is None
            time.sleep(0.05)
        proc.send_signal(getattr(signal, sig))
        _, err = proc.communicate(timeout=60)
    assert proc.returncode == 128 + getattr(signal, sig), err
    assert f"stopped by {sig}" in err
    assert list(tmp_path.iterdir()) == []


def test_a_compare_result_is_not_taken_for_a_scenario(cases):
    code, _, err = shoulderfire_cli("compare", "--config", cases / "a.toml")
    assert code == 2 and "compare result" in error_line(err)
    assert os.path.exists(cases / "a.toml")


def test_an_implausible_value_warns_once_at_the_callers_line():
    import warnings

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        p = sf.Params(K1=2e5)
        p.replace(C2=60.0)
        p.with_control("trained")
        p.replace(K1=2e5)  # the same value: already said
    k1 = [w for w in caught if "K1" in str(w.message)]
    assert len(k1) == 1 and k1[0].filename == __file__
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        p.replace(K1=3e5)  # a new implausible value: said, at this line
    assert len(caught) == 1 and caught[0].filename == __file__
