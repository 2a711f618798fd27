"""Scenario files are checked for types and values, not only key names; the command
line refuses what it would otherwise ignore or guess."""
import pytest

from conftest import error_line, shoulderfire_cli


@pytest.mark.parametrize("body,match", [
    ('[params]\nmodel = ["spatial"]', "`params.model` must be a string, got ['spatial'] (a list)"),
    ('[params]\nmodel = "spacial"', "did you mean 'spatial'"),
    ("[sobol]\nbounds = [1000, 3000]", "must be a table of field = [low, high]"),
    ("[sobol]\nbounds = { K1 = [1000] }", "must be [low, high]"),
    ("[sobol]\nbounds = { k1 = [1000, 3000] }", "did you mean 'K1'"),
    ('[sobol]\nsecond_order = "false"', "true or false (unquoted)"),
    ('[params]\nper_degree = "no"', "true or false"),
    ('[params]\nK1 = "2000"', "must be a number"),
    ("[burst]\nrounds = 3.5", "must be an integer"),
    ('[solver]\nmethod = "rk45"', "must be one of 'dopri5', 'dop853'"),
    ('[sensitivity]\nobjective = "group_size"', "did you mean 'extreme_spread' or 'mean_radius'"),
    ("[montecarlo.dists]\nK9 = \"normal:rel_sd=0.1\"", "'K9' is not a field"),
    ('[montecarlo]\nnames = "K1"', "unknown key"),
    ("[burst]\ntable = { t = [0, 1], force = [\"a\", 2] }", "list of numbers"),
    ("[target]\nshape = \"circle\"", "must be one of 'rectangle', 'ellipse'"),
])
def test_bad_values_are_named_with_what_they_must_be(tmp_path, body, match):
    cfg = tmp_path / "s.toml"
    cfg.write_text(body + "\n")
    code, _, err = shoulderfire_cli("sobol", "--config", cfg, "-q")
    assert code == 2 and match in error_line(err), err


def test_abbreviated_options_are_refused():
    code, _, err = shoulderfire_cli("simulate", "--round", "5")
    assert code == 2 and "did you mean --rounds" in error_line(err)
    code, _, err = shoulderfire_cli("simulate", "--rou", "5")
    assert code == 2 and "unrecognized option --rou" in error_line(err)


@pytest.mark.parametrize("argv", [
    ("optimize", "--vary", "K1=1000:3000", "--vary", "K1=2000:4000"),
    ("montecarlo", "--dist", "K1=normal:rel_sd=0.1", "--dist", "K1=normal:rel_sd=0.2"),
    ("sobol", "--bound", "K1=1:2", "--bound", "K1=3:4"),
])
def test_a_repeated_field_is_refused(argv):
    code, _, err = shoulderfire_cli(*argv)
    assert code == 2 and "more than once" in error_line(err)


@pytest.mark.parametrize("argv,needs", [
    (("optimize", "--vary", "K1=1000:3000", "--robust-n", "10"), "--robust"),
    (("optimize", "--vary", "K1=1000:3000", "--robust-stat", "p95"), "--robust"),
    (("simulate", "--history-points", "10"), "--history"),
    (("simulate", "--per-degree"), "--K2 and --C2"),
])
def test_an_option_without_the_one_it_needs_is_refused(argv, needs):
    code, _, err = shoulderfire_cli(*argv)
    assert code == 2 and needs in error_line(err)


def test_fit_keeps_the_model_it_is_told(tmp_path):
    data = tmp_path / "yaw.csv"
    data.write_text("t (ms),pitch (mrad),yaw (mrad)\n0,0,0\n50,2,0.1\n100,3,0.2\n150,4,0.2\n200,5,0.3\n250,6,0.3\n")
    code, _, err = shoulderfire_cli("fit", data, "--model", "planar", "--fit", "K2", "--rounds", "2")
    assert code == 2 and "needs the spatial model" in error_line(err)


def test_the_reference_scenario_file_is_generated_and_every_key_reads_back():
    """docs/scenario.toml is example_scenario()'s output; every table and key of the
    reader's schema is in it, and the file with every key's line uncommented passes the
    reader's checks (names and kinds)."""
    import re
    from pathlib import Path

    import tomllib

    from shoulderfire.command import config

    text = config.example_scenario()
    page = Path(__file__).resolve().parents[2] / "docs" / "scenario.toml"
    assert page.read_text() == text, "regenerate docs/scenario.toml from shoulderfire.command.config.example_scenario()"
    assert config.check(tomllib.loads(text)) == {t: {} for t, keys in config.SCHEMA.items() if keys}
    live, table, documented = [], None, {}
    for line in text.splitlines():
        head = re.fullmatch(r"\[([\w-]+)\]", line)
        if head:
            table = head.group(1)
            documented[table] = set()
        key = re.fullmatch(r"# ([\w-]+) =( .+)?", line)
        if table and key and key.group(1) in config.SCHEMA[table]:
            documented[table].add(key.group(1))
            if key.group(2):  # a default to uncomment
                line = line[2:]
        live.append(line)
    assert documented == {t: set(keys) for t, keys in config.SCHEMA.items() if keys}
    config.check(tomllib.loads("\n".join(live)), "the uncommented example")


def test_an_alias_table_is_refused_with_the_commands_own_name(tmp_path):
    cfg = tmp_path / "old.toml"
    cfg.write_text('[fit]\nfit = ["K1"]\n')
    code, _, err = shoulderfire_cli("calibrate", "--config", cfg)
    assert code == 2 and "[fit] is [calibrate]" in err, err
