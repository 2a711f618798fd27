"""What a new user trips over (issue 13): the real entry point in a subprocess where exit
codes and stderr matter, results and reports in the REPL."""
import json
import os
import subprocess
import sys
import time
import warnings

import matplotlib

matplotlib.use("Agg")

import numpy as np
import pytest

import shoulderfire as sf
from shoulderfire.analyses import montecarlo, sensitivity
from shoulderfire.plots import plotting


def run(*argv, timeout=120):
    """`shoulderfire ARGV` as a user runs it: its exit code, stdout and stderr."""
    proc = subprocess.run([sys.executable, "-m", "shoulderfire", *argv], capture_output=True, text=True,
                          timeout=timeout, env={**os.environ, "PYTHONWARNINGS": ""})
    return proc.returncode, proc.stdout, proc.stderr


def test_output_paths_are_checked_before_any_work_by_one_rule(tmp_path):
    for flag in ("--plot", "--json", "--csv"):
        t = time.perf_counter()
        code, out, err = run("montecarlo", "--n", "1000000", flag, str(tmp_path / "nodir" / "f.png"))
        assert code == 2 and time.perf_counter() - t < 20, (flag, err)
        assert "does not exist" in err and ".shoulderfire-tmp" not in err and err.count("\n") == 1
    code, _, err = run("paper", "--outdir", str(tmp_path / "nodir" / "deeper"))
    assert code == 2 and "does not exist" in err
    code, _, err = run("paper", "--outdir", str(tmp_path / "figs"), "--threads", "2")
    assert code == 0 and (tmp_path / "figs" / "figure3.png").exists()


def test_the_per_degree_trap_warns(recwarn):
    with pytest.warns(sf.ParameterWarning, match="from_paper"):
        sf.Params(K2=0.96)
    with pytest.warns(sf.ParameterWarning, match="C2 = 1.13"):
        sf.simulate_batch({"C2": [1.13, 64.7]})
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        sf.Params.from_paper(K2=0.96, C2=1.13)  # the paper's values, converted: no warning
        sf.simulate_batch({"K2": [27.5, 82.5]})
    code, out, err = run("simulate", "--K2", "0.96")
    assert code == 0 and err.startswith("shoulderfire: warning: K2 = 0.96 N m/rad") and "--per-degree" in err
    assert "validation.py" not in err and err.count("\n") == 1
    assert run("simulate", "--K2", "0.96", "--per-degree")[2] == ""


def test_help_says_what_each_option_is_with_one_spelling():
    code, out, _ = run("simulate", "--help")
    assert code == 0
    assert "weapon mass M_A (kg)" in out and "--delta-p" in out and "--delta_p" not in out
    assert "--threads" not in out and "--scheduler" not in out  # they do nothing on one trajectory
    a = json.loads(run("simulate", "--delta_p", "0.03", "--json")[1])
    b = json.loads(run("simulate", "--delta-p", "0.03", "--json")[1])
    assert a["theta_end_mrad"] == b["theta_end_mrad"] != json.loads(run("simulate", "--json")[1])["theta_end_mrad"]
    for command in ("fit", "optimize", "paper"):
        assert "--scheduler" not in run(command, "--help")[1], command
    assert run("--version")[1].strip() == f"shoulderfire {sf.__version__}"


def test_one_name_per_output_everywhere():
    code, out, err = run("optimize", "--objective", "spread", "--vary", "K1=1500:2500", "--maxiter", "2", "--json",
                         "-q")
    assert code == 0 and json.loads(out)["objective"] == "burst_spread"
    code, out, err = run("sensitivity", "--objective", "spread", "--points", "3", "--json")
    assert code == 0 and json.loads(out)["objective"] == "burst_spread"
    code, _, err = run("sobol", "--objective", "shot_sprad")
    assert code == 2 and "did you mean 'shot_spread'" in err


def test_options_that_would_do_nothing_are_refused_or_not_offered():
    code, _, err = run("sobol", "--range", "200", "--n", "8")
    assert code == 2 and "--range has no effect on 'theta_end'" in err
    near = json.loads(run("sobol", "--objective", "burst_spread", "--n", "8", "--seed", "1", "--json")[1])
    far = json.loads(run("sobol", "--objective", "burst_spread", "--n", "8", "--seed", "1", "--range", "200",
                         "--json")[1])
    assert near["parameters"]["K1"]["S1"] == pytest.approx(far["parameters"]["K1"]["S1"], rel=1e-9)
    code, _, err = run("simulate", "--scheduler", "tcp://127.0.0.1:1")
    assert code == 2 and "unrecognized option --scheduler" in err
    t = time.perf_counter()
    code, _, err = run("sobol", "--n", "8", "--scheduler", "tcp://127.0.0.1:1")
    assert code == 2 and time.perf_counter() - t < 30 and "scheduler" in err.lower() and err.count("\n") == 1


def test_one_threads_rule_and_typos_get_a_suggestion():
    for command in ("montecarlo", "sobol", "fit", "optimize", "paper", "sensitivity", "morris"):
        code, _, err = run(command, "--threads", "0")
        assert code == 2 and "`threads` must be an integer >= 1" in err, command
    code, _, err = run("simulate", "--impluse", "6")
    assert code == 2 and err.strip() == ("shoulderfire simulate: unrecognized option --impluse; did you mean "
                                         "--impulse? (--help lists the options)")
    code, _, err = run("montecarol")
    assert code == 2 and "did you mean 'montecarlo'" in err


def test_quiet_and_no_progress_bar_off_a_terminal():
    for argv in (("sensitivity", "--points", "3"), ("morris", "--trajectories", "2"), ("montecarlo", "--n", "100")):
        code, _, err = run(*argv)
        assert code == 0 and err == "", argv  # stderr is a pipe: no bar
        assert run(*argv, "--quiet")[0] == 0


def test_progress_bar_on_a_terminal(monkeypatch):
    from shoulderfire.util import progress

    monkeypatch.setattr(sys.stderr, "isatty", lambda: True)
    from tqdm import tqdm

    b = progress.bar(True, 10, "x")
    assert isinstance(b, tqdm)
    b.close()
    assert type(progress.bar(False, 10, "x")).__name__ == "_Silent"


def test_results_have_a_short_repr_and_the_same_names():
    res, batch = sf.simulate(), sf.simulate_batch({"K1": np.linspace(1500, 2500, 1000)})
    for obj in (res, batch, sensitivity.oat(points=3), sensitivity.morris(trajectories=2, seed=1),
                montecarlo.run(dists={"K1": "normal:rel_sd=0.1"}, n=50, seed=1, progress=False)):
        text = repr(obj)
        assert len(text) < 400 and "array(" not in text, text
        assert obj._repr_html_().startswith("<b>")
    assert "theta_end=8.494 mrad" in repr(res) and "y=(4," in repr(res)
    assert isinstance(res.status, sf.Status) and res.message == res.status.message
    assert batch.status.dtype == np.int8 and batch.messages[0] == sf.Status(batch.status[0]).message
    assert batch.success.dtype == bool and isinstance(res.success, bool)


def test_units_on_every_printed_number_and_the_same_in_table_and_plot():
    res = sensitivity.morris(trajectories=4, seed=1)
    unit, scale = res.display()
    assert unit == "mrad per range" and f"indices in {unit}" in res.report()
    ax = res.plot()
    assert f"({unit})" in ax.get_ylabel()
    np.testing.assert_allclose([p.get_height() for p in ax.patches], scale * res.indices["mu_star"])
    assert "fraction of variance" in sensitivity.sobol(n=8, seed=1).report()
    mc = montecarlo.run(dists={"K1": "normal:rel_sd=0.1"}, n=400, seed=1, progress=False)
    ax = mc.plot_histogram()
    p5, p95 = (line for line in ax.lines if line.get_label().startswith("P"))
    assert p5.get_linestyle() != p95.get_linestyle() and "mrad" in p5.get_label()
    axes = sf.simulate(t_eval=np.linspace(0, 0.3, 31)).plot()
    assert "shot starts" in [t.get_text() for t in axes[0].get_legend().get_texts()]
    plotting._pyplot().close("all")


def test_reports_say_what_each_number_is():
    code, out, _ = run("simulate", "--rounds", "1")
    assert "1 round," in out and "1 rounds" not in out
    mc = montecarlo.run(dists={"K1": "normal:rel_sd=0.1"}, n=200, seed=1, progress=False).report()
    assert "median |v - MPI|" in mc and "half the shots" in mc
    failed = sensitivity.oat(points=3, max_steps=5)
    assert failed.ranking == [] and set(failed.failed()) == {"K1", "K2", "C1", "C2"}
    assert "not ranked" in failed.report()
    t = np.linspace(0, 0.25, 60)
    r = sf.simulate(sf.Params(K1=2500.0), t_eval=t)
    fit = sf.calibrate({"t": t, "recoil": r.recoil}, fit=("K1",))
    assert fit.message.startswith("converged") and "`" not in fit.report()
    best = sf.optimize("theta_end", vary={"X0": (0.15, 0.25)}, maxiter=5, popsize=5, seed=1)
    assert best.on_bounds() == {"X0": "upper"} and "the optimum may lie beyond it" in best.report()
    assert "mrad" in best.report().splitlines()[0]


def test_fit_reports_units_and_poorly_determined_parameters():
    import pathlib

    csv = pathlib.Path(__file__).resolve().parents[2] / "docs" / "example_recoil.csv"
    code, out, err = run("fit", str(csv))
    # Recoil alone cannot tell K2 and C2 (the pitch's) from the trigger offset: said, with rc 0.
    assert code == 0 and "recoil" in out and " m/s" in out and "not identifiable" in out and "K2" in out
    # A yaw channel plots with its unit (the calibration plot knew only the planar channels).
    t = np.linspace(0, 0.25, 40)
    r = sf.simulate(sf.SpatialParams(K3=120.0), t_eval=t)
    fit = sf.calibrate({"t": t, "yaw": r.yaw}, fit=("K3",))
    axes = fit.plot()
    assert "mrad" in axes[0].get_ylabel() and "spatial" in axes[0].get_figure()._suptitle.get_text()
    plotting._pyplot().close("all")


def test_a_shown_progress_bar_splits_the_design_without_changing_it(monkeypatch):
    quiet = sensitivity.oat(names=("K1", "C2"), points=9000, progress=False)
    monkeypatch.setattr(sys.stderr, "isatty", lambda: True)
    shown = sensitivity.oat(names=("K1", "C2"), points=9000, progress=True)  # 18,001 rows: two chunks
    for n in ("K1", "C2"):
        np.testing.assert_array_equal(shown.curves[n], quiet.curves[n])
