"""The one rule for a run's outputs, and how paths and files are read."""
import json
import pathlib

import numpy as np
import pytest

import shoulderfire as sf
from conftest import error_line, shoulderfire_cli
from shoulderfire.analyses import calibration

DATA = "t (ms),recoil (mm)\n0,0\n50,-10\n100,-20\n150,-25\n200,-28\n"


def test_an_output_may_not_replace_an_input(tmp_path):
    data = tmp_path / "measured.csv"
    data.write_text(DATA)
    code, _, err = shoulderfire_cli("fit", data, "--fit", "K1", "--csv", data)
    assert code == 2 and "would destroy the input" in error_line(err)
    assert data.read_text() == DATA
    cfg = tmp_path / "s.toml"
    cfg.write_text("[params]\nK1 = 2500.0\n")
    code, _, err = shoulderfire_cli("simulate", "--config", cfg, "--json", cfg)
    assert code == 2 and "input --config" in error_line(err) and cfg.read_text() == "[params]\nK1 = 2500.0\n"
    # A data file named by the scenario file counts too, through another spelling of its path.
    cfg.write_text(f'[calibrate]\ndata = "{data}"\nfit = ["K1"]\n')
    code, _, err = shoulderfire_cli("fit", "--config", cfg, "--json", tmp_path / "." / "measured.csv")
    assert code == 2 and "destroy the input" in error_line(err) and data.read_text() == DATA
    # The scenario files compare reads are inputs too.
    other = tmp_path / "other.toml"
    other.write_text("[params]\nC2 = 32.0\n")
    code, _, err = shoulderfire_cli("compare", cfg, other, "--csv", other)
    assert code == 2 and "input SCENARIO" in error_line(err) and other.read_text() == "[params]\nC2 = 32.0\n"


def test_two_outputs_may_not_share_a_path(tmp_path):
    out = tmp_path / "x"
    code, _, err = shoulderfire_cli("simulate", "--json", out, "--csv", out)
    assert code == 2 and "both write to" in error_line(err) and not out.exists()
    code, _, err = shoulderfire_cli("simulate", "--json", "--csv")  # both to standard output
    assert code == 2 and "standard output" in error_line(err)
    link = tmp_path / "link"
    link.symlink_to(out)
    code, _, err = shoulderfire_cli("simulate", "--json", out, "--plot", link)
    assert code == 2 and "both write to" in error_line(err)
    # Devices may take several outputs.
    code, _, _ = shoulderfire_cli("simulate", "--json", "/dev/null", "--csv", "/dev/null")
    assert code == 0


def test_a_directory_or_an_empty_path_is_refused_before_any_work(tmp_path):
    for option in ("--json", "--csv", "--history"):
        code, _, err = shoulderfire_cli("simulate", option, tmp_path)
        assert code == 2 and "is a directory" in error_line(err)
        code, out, err = shoulderfire_cli("simulate", option, "")
        assert code == 2 and "empty path" in error_line(err) and out == ""


def test_paths_are_str_or_pathlib_never_file_descriptors(tmp_path):
    csv = tmp_path / "m.csv"
    csv.write_text(DATA)
    res = sf.calibrate(pathlib.Path(csv), fit=["K1"], burst=sf.Burst(rounds=2), t0=0.0, progress=False)
    assert res.values["K1"] > 0
    with pytest.raises(sf.InputTypeError, match="file path"):
        sf.Burst.from_pressure_csv(0, 5.7)  # open(0) would read standard input
    with pytest.raises(sf.InputTypeError, match="CSV path"):
        sf.calibrate(3, fit=["K1"], progress=False)
    cfg = tmp_path / "s.toml"
    cfg.write_text("[ammunition]\npressure = 0\nbore_diameter = 5.7\n")
    code, _, err = shoulderfire_cli("simulate", "--config", cfg)
    assert code == 2 and "must be a string" in error_line(err)
    from shoulderfire.command import config

    empty = tmp_path / "empty.toml"
    empty.write_text("")
    assert config.load(empty) == {}


def test_a_byte_order_mark_is_read(tmp_path):
    csv = tmp_path / "bom.csv"
    csv.write_bytes("\ufeff".encode() + DATA.encode())
    assert calibration.read_csv(str(csv))["t"][1] == pytest.approx(0.05)
    cfg = tmp_path / "bom.toml"
    cfg.write_bytes("\ufeff[params]\nK1 = 2500.0\n".encode())
    code, out, err = shoulderfire_cli("simulate", "--config", cfg, "--json")
    assert code == 0, err
    assert json.loads(out)["inputs"]["params"]["K1"] == 2500.0


def test_measured_data_must_state_their_units(tmp_path):
    raw = tmp_path / "raw.csv"
    raw.write_text("t,recoil\n0,0\n0.05,-0.01\n0.1,-0.02\n0.15,-0.025\n0.2,-0.028\n")
    code, _, err = shoulderfire_cli("fit", raw, "--fit", "K1")
    assert code == 2 and "need their unit" in error_line(err)
    with pytest.raises(sf.InputError, match="need their unit"):
        sf.calibrate(str(raw), fit=["K1"], progress=False)
    got = calibration.read_csv(str(raw), units={"t": "ms", "recoil": "mm"})
    assert got["t"][1] == pytest.approx(5e-5) and got["recoil"][1] == pytest.approx(-1e-5)
    with pytest.raises(sf.InputError, match="not columns"):
        calibration.read_csv(str(raw), units={"t": "s", "recoil": "m", "pitch": "rad"})
    with pytest.raises(sf.InputError, match="line 3"):
        (tmp_path / "bad.csv").write_text("t (s),recoil (m)\n0,0\n0.1,abc\n")
        calibration.read_csv(str(tmp_path / "bad.csv"))


def test_an_absurd_fit_says_so(tmp_path):
    # Measured in ms, labelled seconds: the model cannot follow it.
    t = np.linspace(0, 0.3, 61)
    res = sf.simulate(t_eval=t)
    bad = tmp_path / "ms_as_s.csv"
    bad.write_text("t (s),pitch (mrad)\n" + "".join(f"{1e3 * a},{1e3 * p}\n" for a, p in zip(t, res.pitch)))
    with pytest.warns(sf.CalibrationWarning, match="does not explain the data"):
        with pytest.warns(sf.ParameterWarning):
            fit = sf.calibrate(str(bad), fit=["K2", "C2"], progress=False, max_steps=10**6)
    assert not fit.plausible and "units" in fit.report()
    good = tmp_path / "good.csv"
    good.write_text("t (ms),pitch (mrad)\n" + "".join(f"{1e3 * a},{1e3 * p}\n" for a, p in zip(t, res.pitch)))
    assert sf.calibrate(str(good), fit=["K2", "C2"], progress=False).plausible
