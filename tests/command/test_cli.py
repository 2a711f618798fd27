"""The command line, run in-process through main(argv)."""
import json

import numpy as np
import pytest

import shoulderfire as sf
from shoulderfire.analyses import montecarlo, sensitivity
from shoulderfire.command.cli import main


def test_simulate_prints_the_summary(capsys):
    assert main(["simulate"]) == 0
    out = capsys.readouterr().out
    res = sf.simulate()
    assert f"{1e3 * res.theta_end:.4f} mrad" in out
    assert f"{1e3 * res.shot_angles[-1]:.4f} mrad at its muzzle exit" in out  # the climb at the last shot
    assert f"{100 * np.tan(res.launch_angles[-1]):.4f} m above the aim point" in out  # where that bullet goes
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


def test_method_reaches_the_engine_from_the_line_and_the_file(tmp_path, capsys):
    res = sf.simulate(rtol=1e-9, atol=1e-12, method="dop853")
    assert main(["simulate", "--json", "--method", "dop853", "--rtol", "1e-9", "--atol", "1e-12"]) == 0
    assert json.loads(capsys.readouterr().out)["theta_end_mrad"] == 1e3 * res.theta_end
    assert main(["simulate", "--method", "dop853"]) == 0
    assert "; dop853" in capsys.readouterr().out.splitlines()[0]
    cfg = tmp_path / "scenario.toml"
    cfg.write_text('[solver]\nmethod = "dop853"\nrtol = 1e-9\natol = 1e-12\n')
    argv = ["montecarlo", "--config", str(cfg), "--n", "64", "--seed", "3", "--dist", "K1=normal:rel_sd=0.1",
            "--csv", "--quiet"]
    assert main(argv) == 0
    rows = dict(line.split(",", 1) for line in capsys.readouterr().out.splitlines()[1:])
    kw = dict(dists={"K1": "normal:rel_sd=0.1"}, n=64, seed=3, rtol=1e-9, atol=1e-12, progress=False)
    mean = {m: montecarlo.run(method=m, **kw).summary["theta_end"]["mean"] for m in sf.METHODS}
    assert mean["dop853"] != mean["dopri5"]  # the pairs differ in the last bits: the check can fail
    assert float(rows["theta_end.mean"]) == pytest.approx(mean["dop853"], rel=1e-15)


def test_simulate_plot_writes_a_png(tmp_path, capsys):
    path = tmp_path / "fig3.png"
    assert main(["simulate", "--plot", str(path)]) == 0
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 10_000
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".shoulderfire-")]


@pytest.mark.parametrize("argv,match", [
    (["simulate", "--K1", "-5"], "`K1` must be finite and >= 0"),
    (["simulate", "--bogus"], "shoulderfire simulate: unrecognized option --bogus"),
    (["simulate", "--K1", "stiff"], "invalid float value"),
    (["simulate", "--shape", "square"], "invalid choice"),
    (["simulate", "--method", "rk4"], "argument --method: invalid choice: 'rk4'"),
    (["simulate", "--duration", "0.5"], "longer than the shot period"),
    (["nonsense"], "unknown command 'nonsense'"),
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


def test_sensitivity_command_matches_the_api(capsys, tmp_path):
    out = tmp_path / "oat.json"
    assert main(["sensitivity", "--points", "3", "--names", "K1,C2", "--json", str(out),
                 "--plot", str(tmp_path / "oat.png")]) == 0
    data = json.loads(out.read_text())
    api = sensitivity.oat(names=("K1", "C2"), points=3)
    assert data["ranking"] == api.ranking
    assert data["parameters"]["C2"]["spread"] == pytest.approx(api.spread["C2"], rel=1e-12)
    assert (tmp_path / "oat.png").stat().st_size > 5000


def test_montecarlo_command_csv_and_seed(capsys):
    assert main(["montecarlo", "--n", "200", "--seed", "4", "--dist", "K1=normal:rel_sd=0.1",
                 "--csv", "--no-progress"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0] == "key,value"
    rows = dict(line.split(",", 1) for line in lines[1:])
    api = montecarlo.run(dists={"K1": "normal:rel_sd=0.1"}, n=200, seed=4, progress=False)
    assert float(rows["theta_end.mean"]) == pytest.approx(api.summary["theta_end"]["mean"], rel=1e-12)


def test_sobol_and_morris_commands(capsys):
    assert main(["sobol", "--n", "16", "--seed", "1", "--names", "K1,C2", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["method"] == "sobol" and set(data["parameters"]) == {"K1", "C2"}
    assert main(["morris", "--trajectories", "4", "--seed", "1", "--bound", "K1=1000:3000"]) == 0
    out = capsys.readouterr().out
    assert "Morris indices" in out and "ranking" in out


def test_paper_command_prints_side_by_side(capsys, tmp_path):
    """The model's side of the table, computed independently: each parameter swept over
    +-50 % (21 points) by its own batch, the spread of the shot at 100 m that theta_end
    points to; the paper's printed side is the constant it quotes (plumbing)."""
    assert main(["paper", "--outdir", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    rows = {ln.split()[0]: ln.split() for ln in out.splitlines() if ln.strip()[:2] in ("K1", "K2", "C1", "C2")}
    base = sf.Params()
    spread = {}
    for name in ("K1", "K2", "C1", "C2"):
        theta = sf.simulate_batch({name: getattr(base, name) * np.linspace(0.5, 1.5, 21)}).theta_end
        spread[name] = 100.0 * (np.tan(theta.max()) - np.tan(theta.min()))
        assert float(rows[name][1]) == pytest.approx(spread[name], abs=5e-5)
    assert float(rows["C2"][1]) > 5 * float(rows["K2"][1])
    ranking = " > ".join(sorted(spread, key=spread.get, reverse=True))
    assert f"shoulderfire {ranking};" in out
    for name, value in (("K1", 0.0237), ("K2", 0.0063), ("C1", 0.0698), ("C2", 0.3496)):  # the paper's, quoted
        assert float(rows[name][3]) == value
    assert (tmp_path / "figure3.png").exists() and (tmp_path / "figure5.png").exists()


def test_config_file_drives_the_scenario(tmp_path, capsys):
    cfg = tmp_path / "scenario.toml"
    cfg.write_text(
        "[params]\nK2 = 1.5\nper_degree = true\n\n"
        "[burst]\nrounds = 2\ntable = { t = [0.0, 0.001, 0.003], force = [0.0, 4000.0, 0.0] }\n\n"
        "[solver]\nt_end = 0.25\ngravity = \"raw\"\n")
    assert main(["simulate", "--config", str(cfg), "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    burst = sf.Burst.tabulated([0.0, 0.001, 0.003], [0.0, 4000.0, 0.0], rounds=2)
    res = sf.simulate(sf.Params.from_paper(K2=1.5), burst, t_end=0.25, gravity="raw")
    assert data["theta_end_mrad"] == pytest.approx(1e3 * res.theta_end, rel=1e-12)
    # The command line overrides the file.
    assert main(["simulate", "--config", str(cfg), "--json", "--rounds", "3"]) == 0
    assert len(json.loads(capsys.readouterr().out)["shots"]) == 3


@pytest.mark.parametrize("text,match", [
    ("[params]\nK9 = 1\n", "unknown key `params.K9`"),
    ("[plots]\nx = 1\n", "unknown table [plots]"),
    ("[params\n", "not valid TOML"),
    ("[montecarlo]\nn = 10\n[montecarlo.dists]\nK1 = \"normal:foo=1\"\n", "unknown key"),
    ("[burst]\ntable = [1, 2]\n", "`burst.table` must be"),
])
def test_bad_config_files(tmp_path, capsys, text, match):
    cfg = tmp_path / "bad.toml"
    cfg.write_text(text)
    cmd = "montecarlo" if "montecarlo" in text else "simulate"
    argv = [cmd, "--config", str(cfg)] + (["--no-progress"] if cmd == "montecarlo" else [])
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert match in err and "\n" not in err


def test_missing_config_file(capsys):
    assert main(["simulate", "--config", "/nonexistent/x.toml"]) == 2
    assert "no such file" in capsys.readouterr().err


def test_interrupted_writes_leave_no_file(tmp_path):
    from shoulderfire.util._io import atomic_path, write_text

    target = tmp_path / "out.json"
    with pytest.raises(KeyboardInterrupt):
        with atomic_path(str(target)) as tmp:
            with open(tmp, "w") as fh:
                fh.write("{ half")
            raise KeyboardInterrupt
    assert list(tmp_path.iterdir()) == []
    write_text(str(target), "{}\n")
    assert target.read_text() == "{}\n" and list(tmp_path.iterdir()) == [target]


def test_ctrl_c_in_the_cli_exits_130(monkeypatch, capsys, tmp_path):
    import shoulderfire.analyses.montecarlo as mc

    def interrupted(*a, **k):
        raise KeyboardInterrupt

    monkeypatch.setattr(mc, "run", interrupted)
    out = tmp_path / "mc.json"
    assert main(["montecarlo", "--n", "10", "--json", str(out)]) == 130
    assert "interrupted" in capsys.readouterr().err and not out.exists()


def test_options_and_scenario_keys_come_from_one_table():
    from shoulderfire.command import config, options
    from shoulderfire.command.cli import build_parser

    sub = next(a for a in build_parser()._actions if a.dest == "command")
    for command, (_, opts) in options.COMMANDS.items():
        dests = {a.dest for a in sub.choices[command]._actions}
        assert {o.attr for o in opts} <= dests
        assert set(config.SCHEMA[command]) == {o.key for o in opts if o.in_file}


def test_fit_optimize_and_simulate_read_their_own_tables(tmp_path, capsys):
    t = np.linspace(0.001, 0.2, 40)
    res = sf.simulate(sf.Params(K1=2600.0), sf.Burst(rounds=1), t_eval=t, t_end=0.2)
    data = tmp_path / "d.csv"
    data.write_text("t (s),recoil (m)\n" + "".join(f"{a},{b}\n" for a, b in zip(t, res.recoil)))
    cfg = tmp_path / "s.toml"
    cfg.write_text(f'[burst]\nrounds = 1\n[solver]\nt_end = 0.2\n[calibrate]\ndata = "{data}"\nfit = ["K1"]\n'
                   '[optimize]\nmaxiter = 3\nseed = 1\nobjective = "peak_recoil"\nvary = { K1 = [1000.0, 4000.0] }\n'
                   "[simulate]\nrange_m = 250.0\n")
    assert main(["fit", "--config", str(cfg), "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["values"]["K1"] == pytest.approx(2600.0, rel=1e-3)
    assert main(["optimize", "--config", str(cfg), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["objective"] == "peak_recoil" and 1000.0 <= out["values"]["K1"] <= 4000.0
    assert main(["simulate", "--config", str(cfg), "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["range_m"] == 250.0


def test_reports_live_on_the_results(capsys):
    # The CLI prints exactly the result's own report.
    res = sf.simulate()
    assert main(["simulate"]) == 0
    assert capsys.readouterr().out.strip() == res.report(100.0).strip()
    oat = sensitivity.oat(points=5)
    assert main(["sensitivity", "--points", "5"]) == 0
    assert capsys.readouterr().out.strip() == oat.report().strip()
    assert "spread (m at 100 m)" in oat.report() and "mrad" in res.report() and "mm" in res.report()
