"""The operating group on the command line and in scenario files: its options reach the
solve, the report and the JSON say what the mechanism did, a result file replays itself."""
import json

import pytest

import shoulderfire as sf
from shoulderfire.analyses import sensitivity
from shoulderfire.command.cli import main
from shoulderfire.inputs.mechanism import BUFFERS


def test_simulate_with_the_mechanism_matches_the_api(capsys):
    assert main(["simulate", "--mode", "automatic", "--rounds", "4", "--buffer", "H2", "--k-s", "450",
                 "--json", "-"]) == 0
    data = json.loads(capsys.readouterr().out)
    group = sf.OperatingGroup(m_c=BUFFERS["H2"].fields["m_c"], k_s=450.0)
    res = sf.simulate(burst=sf.Burst(rounds=4, group=group))
    c = data["cycle"]
    assert c["cyclic_rate_rpm"] == res.cycle.cyclic_rate[0] and c["rounds_fired"] == 4
    assert c["shot_times_ms"] == [1e3 * t for t in res.cycle.shot_times[0]]
    assert c["outcome"] == "complete" and c["group"]["k_s"] == 450.0
    assert [s["muzzle_exit_ms"] for s in data["shots"]] == [1e3 * t for t in res.muzzle_exit_times]
    assert data["theta_end_mrad"] == 1e3 * res.theta_end


def test_the_report_says_what_the_mechanism_did(capsys):
    assert main(["simulate", "--mode", "automatic", "--rounds", "5", "--j-c", "1.2"]) == 0
    out = capsys.readouterr().out
    res = sf.simulate(burst=sf.Burst(rounds=5, group=sf.OperatingGroup(J_c=1.2)))
    assert f"short-stroke: 1 of 5 rounds fired, the solve ended at {1e3 * res.t_reached:.2f} ms" in out
    assert f"{1e3 * res.cycle.travel[0, 0]:.2f}" in out
    assert "nan mrad" not in out


def test_a_result_file_replays_the_mechanism(capsys, tmp_path):
    path = tmp_path / "res.json"
    assert main(["simulate", "--mode", "semi", "--pull-interval", "0.05", "--rounds", "3", "--json", str(path)]) == 0
    first = json.loads(path.read_text())
    assert main(["simulate", "--config", str(path), "--json", str(tmp_path / "again.json")]) == 0
    again = json.loads((tmp_path / "again.json").read_text())
    assert again["cycle"] == first["cycle"] and again["theta_end_mrad"] == first["theta_end_mrad"]


@pytest.mark.parametrize("argv, match", [
    (["simulate", "--m-c", "0.4"], "--mode automatic or semi"),
    (["simulate", "--mode", "burst"], "invalid choice"),
    (["simulate", "--mode", "automatic", "--m-c", "9"], "m_c"),
    (["simulate", "--mode", "automatic", "--buffer", "H4"], "invalid choice"),
])
def test_bad_mechanism_options_get_one_line(argv, match, capsys):
    assert main(argv) == 2
    assert match in capsys.readouterr().err


def test_sensitivity_of_the_rate_over_the_mechanism(capsys, tmp_path):
    out = tmp_path / "oat.json"
    assert main(["sensitivity", "--mode", "automatic", "--rounds", "4", "--names", "m_c,k_s", "--points", "3",
                 "--span", "0.1", "--objective", "cyclic_rate", "--json", str(out)]) == 0
    data = json.loads(out.read_text())
    api = sensitivity.oat(burst=sf.Burst(rounds=4, group=sf.OperatingGroup()), names=("m_c", "k_s"), points=3,
                          span=0.1, objective="cyclic_rate", progress=False)
    assert data["ranking"] == api.ranking == ["m_c", "k_s"]
    assert data["parameters"]["m_c"]["spread"] == pytest.approx(api.spread["m_c"], rel=1e-12)
