"""Every plot renders to a non-empty PNG, on a given axes or a new one."""
import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
import numpy as np
import pytest

import shoulderfire as sf
from shoulderfire import montecarlo, plotting, sensitivity


def _png_ok(path):
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 5000


@pytest.fixture(scope="module")
def results():
    t = np.linspace(0, 0.3, 301)
    return {
        "sim": sf.simulate(t_eval=t),
        "oat": sensitivity.oat(points=5),
        "mc_all": montecarlo.run(dists={"K1": "normal:rel_sd=0.1"}, n=500, seed=1, keep="all", progress=False),
        "mc": montecarlo.run(dists={"K1": "normal:rel_sd=0.1"}, n=500, seed=1, progress=False),
        "sobol": sensitivity.sobol(n=32, seed=1),
        "morris": sensitivity.morris(trajectories=6, seed=1),
    }


def test_each_plot_renders(results, tmp_path):
    r = results
    draws = {
        "trajectory": lambda: plotting.plot_trajectory(r["sim"]),
        "quantity": lambda: plotting.plot_quantity(r["sim"], "velocity"),
        "overlay": lambda: plotting.plot_overlay(
            [sf.simulate(sf.Params(C2=c), t_eval=np.linspace(0, 0.3, 101)) for c in (30.0, 60.0)], ["C2 30", "C2 60"]),
        "oat": lambda: r["oat"].plot(),
        "tornado": lambda: r["oat"].tornado(),
        "impacts_all": lambda: r["mc_all"].plot_impacts(),
        "impacts_summary": lambda: r["mc"].plot_impacts(),
        "histogram": lambda: r["mc"].plot_histogram(),
        "sobol": lambda: r["sobol"].plot(),
        "morris": lambda: r["morris"].plot(),
    }
    for name, draw in draws.items():
        path = tmp_path / f"{name}.png"
        plotting.save(draw(), str(path))
        _png_ok(path)


def test_plots_use_the_given_axes(results):
    fig, ax = plt.subplots()
    assert plotting.plot_oat(results["oat"], ax=ax) is ax
    assert plotting.plot_quantity(results["sim"], "pitch", ax=ax) is ax
    assert ax.get_xlabel() == "Time (ms)" and "mrad" in ax.get_ylabel()
    plt.close(fig)
    with pytest.raises(ValueError, match="`quantity` must be one of"):
        plotting.plot_quantity(results["sim"], "speed")
