"""The command line, run in-process through main(argv)."""
import json

import numpy as np
import pytest

import shoulderfire as sf
from shoulderfire.cli import main


def test_simulate_prints_the_summary(capsys):
    assert main(["simulate"]) == 0
    out = capsys.readouterr().out
    res = sf.simulate()
    assert f"{1e3 * res.theta_end:.4f} mrad" in out
    assert f"{100 * np.tan(res.theta_end):.4f} m" in out
    assert f"{1e3 * res.peak_recoil:.3f} mm" in out
    for a in res.shot_angles:
        assert f"{1e3 * a:.4f}" in out


def test_simulate_options_reach_the_model(capsys):
    argv = ["simulate", "--json", "--K1", "3000", "--C2", "1.0", "--per-degree", "--rounds", "2",
            "--shape", "triangular", "--impulse", "5", "--gravity", "raw", "--t-end", "0.25"]
    assert main(argv) == 0
    summary = json.loads(capsys.readouterr().out)
    res = sf.simulate(sf.Params.from_paper(K1=3000.0, C2=1.0),
                      sf.Burst(rounds=2, shape="triangular", impulse=5.0), gravity="raw", t_end=0.25)
    assert summary["theta_end_mrad"] == pytest.approx(1e3 * res.theta_end, rel=1e-12)
    assert len(summary["shots"]) == 2


def test_simulate_plot_writes_a_png(tmp_path, capsys):
    path = tmp_path / "fig3.png"
    assert main(["simulate", "--plot", str(path)]) == 0
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 10_000
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".shoulderfire-")]


@pytest.mark.parametrize("argv,match", [
    (["simulate", "--K1", "-5"], "`K1` must be finite and >= 0"),
    (["simulate", "--bogus"], "unrecognized arguments: --bogus"),
    (["simulate", "--K1", "stiff"], "invalid float value"),
    (["simulate", "--shape", "square"], "invalid choice"),
    (["simulate", "--duration", "0.5"], "longer than the shot period"),
    (["nonsense"], "invalid choice"),
])
def test_bad_command_lines_get_one_line_and_exit_2(argv, match, capsys):
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert match in err and "\n" not in err and "Traceback" not in err


def test_failed_solve_exits_1(capsys):
    assert main(["simulate", "--max-steps", "10"]) == 1
    captured = capsys.readouterr()
    assert "max_steps_reached" in captured.out
    assert "maximum number of steps" in captured.err
