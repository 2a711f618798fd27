"""The command line and scenario files with the spatial model and a target."""
import json

import numpy as np
import pytest

import shoulderfire as sf
from shoulderfire.analyses import montecarlo, sensitivity
from shoulderfire.command.cli import main


def _json(capsys):
    return json.loads(capsys.readouterr().out)


def test_simulate_spatial_with_a_target(capsys):
    argv = ["simulate", "--model", "spatial", "--json", "--e", "0.07", "--K3", "60", "--target-width", "0.4",
            "--target-height", "0.8", "--target-shape", "ellipse", "--dispersion", "1.5", "--range", "150"]
    assert main(argv) == 0
    d = _json(capsys)
    res = sf.simulate(sf.SpatialParams(e=0.07, K3=60.0))
    target = sf.Target(width=0.4, height=0.8, shape="ellipse", dispersion_mrad=1.5)
    assert d["model"] == "spatial" and d["psi_end_mrad"] == pytest.approx(1e3 * res.psi_end, rel=1e-12)
    np.testing.assert_allclose([s["h_offset_m"] for s in d["shots"]], 150 * np.tan(res.launch_angles_h))
    np.testing.assert_allclose(d["hits"]["per_shot"], res.hit_probability(target, 150.0), rtol=1e-12)
    assert d["group"]["extreme_spread"] > 0


def test_simulate_spatial_plots_the_yaw_and_the_track(tmp_path, capsys):
    plot, track = tmp_path / "traj.png", tmp_path / "track.png"
    assert main(["simulate", "--model", "spatial", "--plot", str(plot), "--track", str(track),
                 "--target-width", "0.5"]) == 0
    assert plot.read_bytes()[:4] == b"\x89PNG" and track.read_bytes()[:4] == b"\x89PNG"
    assert "yaw at end" in capsys.readouterr().out
    # A bad figure path fails before any work, like the other outputs.
    assert main(["simulate", "--track", str(tmp_path / "nodir" / "t.png")]) == 2


def test_yaw_fields_need_the_spatial_model(capsys):
    assert main(["simulate", "--K3", "10"]) == 2
    assert "--model spatial" in capsys.readouterr().err
    assert main(["paper", "--model", "spatial", "--no-figures"]) == 2


def test_montecarlo_spatial_group_and_hits(tmp_path, capsys):
    plot = tmp_path / "pattern.png"
    argv = ["montecarlo", "--model", "spatial", "--n", "3000", "--seed", "2", "--dist", "e=normal:rel_sd=0.3",
            "--dist", "K1=normal:rel_sd=0.2", "--target-width", "0.5", "--target-height", "1",
            "--dispersion", "1", "--json", "--no-progress", "--keep", "all", "--plot", str(plot)]
    assert main(argv) == 0
    d = _json(capsys)
    res = montecarlo.run(model="spatial", n=3000, seed=2, keep="all", progress=False,
                            dists={"e": "normal:rel_sd=0.3", "K1": "normal:rel_sd=0.2"},
                            target=sf.Target(width=0.5, height=1.0, dispersion_mrad=1.0))
    assert d["group"]["r50"] == pytest.approx(res.summary["group"]["r50"], rel=1e-12)
    assert d["hits"]["expected"] == pytest.approx(res.summary["hits"]["expected"], rel=1e-12)
    assert plot.read_bytes()[:4] == b"\x89PNG"


def test_scenario_file_selects_the_model_and_the_target(tmp_path, capsys):
    cfg = tmp_path / "s.toml"
    cfg.write_text('[params]\nmodel = "spatial"\ne = -0.05\nK2 = 0.96\nper_degree = true\n'
                   '[target]\nwidth = 0.3\nheight = 0.6\n[sobol]\nnames = ["e", "K3"]\nn = 16\nseed = 1\n'
                   'objective = "hit_expected"\n')
    assert main(["sobol", "--config", str(cfg), "--json"]) == 0
    d = _json(capsys)
    want = sensitivity.sobol(sf.SpatialParams(e=-0.05), names=("e", "K3"), n=16, seed=1,
                                objective="hit_expected", target=sf.Target(width=0.3, height=0.6))
    assert d["parameters"]["K3"]["ST"] == pytest.approx(float(want.indices["ST"][1]), rel=1e-12, abs=1e-15)
    bad = tmp_path / "bad.toml"
    bad.write_text('[params]\nmodel = "3d"\n')
    assert main(["simulate", "--config", str(bad)]) == 2
    assert "params.model" in capsys.readouterr().err


def test_optimize_maximises_hits_and_fit_reads_a_yaw_channel(tmp_path, capsys):
    argv = ["optimize", "--model", "spatial", "--vary", "K3=20:300", "--objective", "hit_expected",
            "--target-width", "0.5", "--dispersion", "1", "--maxiter", "3", "--seed", "1", "--json"]
    assert main(argv) == 0
    d = _json(capsys)
    assert 0 < d["fun"] <= 3 and 20 <= d["values"]["K3"] <= 300
    # It maximises: no K3 of a fine scan of the bounds hits more (a scan independent of the optimiser).
    target = sf.Target(width=0.5, height=1.0, dispersion_mrad=1.0)
    scan = sf.simulate_batch({"K3": np.linspace(20.0, 300.0, 281)}, base=sf.SpatialParams())
    best = scan.output("hit_expected", 100.0, target).max()
    assert d["fun"] >= best - 1e-6, (d["fun"], best)
    truth = sf.SpatialParams(K3=120.0)
    t = np.linspace(0.0, 0.25, 80)
    r = sf.simulate(truth, t_eval=t)
    csv = tmp_path / "m.csv"
    csv.write_text("t (ms),pitch (mrad),yaw (mrad)\n"
                   + "".join(f"{1e3 * a},{1e3 * b},{1e3 * c}\n" for a, b, c in zip(t, r.pitch, r.yaw)))
    assert main(["fit", str(csv), "--fit", "K3", "--json"]) == 0
    assert _json(capsys)["values"]["K3"] == pytest.approx(120.0, rel=1e-5)
