"""Every plot writes a PNG (plumbing), draws its result's own numbers (checked against the
result's arrays), and takes a given axes or makes one."""
import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
import numpy as np
import pytest

import shoulderfire as sf
from shoulderfire.analyses import montecarlo, sensitivity
from shoulderfire.plots import plotting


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


def test_each_plot_writes_a_png(results, tmp_path):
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


def test_the_plots_draw_their_results_numbers(results):
    """What is drawn is the result: the trajectory's curves are its recoil, pitch and
    shoulder force in the axes' units; the OAT lines are its curves against the factors;
    the tornado's bars are each parameter's spread of the shot at the range."""
    sim, oat = results["sim"], results["oat"]
    axes = np.ravel(plotting.plot_trajectory(sim))
    p = sim.params
    np.testing.assert_allclose(axes[0].get_lines()[0].get_ydata(), 1e3 * (sim.y[0] - p.X0), rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(axes[2].get_lines()[0].get_ydata(), 1e3 * sim.pitch, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(axes[3].get_lines()[0].get_ydata(), sim.shoulder_force, rtol=1e-12)
    plt.close("all")
    ax = oat.plot()
    lines = {ln.get_label(): ln for ln in ax.get_lines()}
    for name in oat.names:
        np.testing.assert_allclose(lines[name].get_ydata(), 1e3 * np.asarray(oat.curves[name]), rtol=1e-12)
    plt.close("all")
    ax = oat.tornado()
    labels = [t.get_text() for t in ax.get_yticklabels()]
    widths = [bar.get_width() for bar in ax.patches]
    for name, width in zip(labels, widths):
        c = np.asarray(oat.curves[name])
        assert width == pytest.approx(oat.range_m * (np.tan(c.max()) - np.tan(c.min())), rel=1e-3)
    assert labels[-1] == oat.ranking[0]  # the widest bar on top
    plt.close("all")


def test_plots_use_the_given_axes(results):
    fig, ax = plt.subplots()
    assert plotting.plot_oat(results["oat"], ax=ax) is ax
    assert plotting.plot_quantity(results["sim"], "pitch", ax=ax) is ax
    assert ax.get_xlabel() == "Time (ms)" and "mrad" in ax.get_ylabel()
    plt.close(fig)
    with pytest.raises(ValueError, match="`quantity` must be one of"):
        plotting.plot_quantity(results["sim"], "speed")


def test_spatial_plots_draw_their_data(tmp_path):
    t = np.linspace(0, 0.3, 151)
    sim = sf.simulate(model="spatial", t_eval=t)
    axes = plotting.plot_trajectory(sim)
    assert len(axes) == 5 and "Yaw" in axes[4].get_ylabel() and "Shoulder" in axes[3].get_ylabel()
    np.testing.assert_allclose(axes[4].lines[0].get_ydata(), 1e3 * sim.yaw)
    np.testing.assert_allclose(axes[3].lines[0].get_ydata(), sim.shoulder_force)
    marker = axes[3].lines[1]
    assert marker.get_xdata()[0] == pytest.approx(1e3 * sim.shoulder_force_time)
    assert marker.get_ydata()[0] == pytest.approx(sim.peak_shoulder_force)
    np.testing.assert_allclose(axes[1].lines[0].get_ydata(), sim.xdot)  # recoil velocity, not the yaw rate
    target = sf.Target(width=0.5, height=1.0)
    ax = sim.plot_track(target=target)
    np.testing.assert_allclose(ax.collections[0].get_offsets(), sim.impact_points(100.0))
    assert any(p.get_label().startswith("target") for p in ax.patches)
    plotting.save(ax, str(tmp_path / "track.png"))
    _png_ok(tmp_path / "track.png")
    mc = montecarlo.run(dists={"e": "normal:rel_sd=0.3"}, n=600, seed=1, keep="all", model="spatial",
                        target=target, progress=False)
    fig, given = plt.subplots()
    ax = mc.plot_impacts(ax=given)
    assert ax is given
    g = mc.summary["group"]
    labels = [p.get_label() for p in ax.patches]
    assert f"R50 {g['r50']:.3f} m" in labels and f"R90 {g['r90']:.3f} m" in labels
    circle = next(p for p in ax.patches if p.get_label().startswith("R50"))
    assert circle.center == pytest.approx((g["mpi_h"], g["mpi_v"])) and circle.radius == pytest.approx(g["r50"])
    plotting.save(ax, str(tmp_path / "pattern.png"))
    _png_ok(tmp_path / "pattern.png")


def test_burst_track_colours_each_shot_and_keeps_every_shot_visible():
    import matplotlib

    res = sf.simulate(model="spatial", burst=sf.Burst(rounds=1))  # one round: the MPI is on the shot
    ax = res.plot_track()
    assert len(ax.get_figure().axes) == 1  # no continuous colour bar for discrete shots
    mpi = next(line for line in ax.lines if line.get_label().startswith("MPI"))
    assert mpi.get_markerfacecolor() == "none" and mpi.get_zorder() < ax.collections[0].get_zorder()
    five = sf.simulate(model="spatial", burst=sf.Burst(rounds=5)).plot_track()
    colors = five.collections[0].get_facecolors()
    assert len({tuple(c) for c in colors}) == 5
    matplotlib.pyplot.close("all")


def test_convergence_plot_shows_the_baseline():
    import matplotlib

    res = sf.optimize(vary={"C2": (30.0, 90.0)}, maxiter=3, popsize=4, seed=1, progress=False)
    base = sf.simulate().theta_end
    assert res.baseline == pytest.approx(abs(base), rel=1e-12)
    ax = res.plot()
    assert any(np.allclose(line.get_ydata(), res.baseline) for line in ax.lines)
    matplotlib.pyplot.close("all")


def test_summary_pattern_says_it_draws_no_impacts():
    import matplotlib

    from shoulderfire.analyses import montecarlo
    from shoulderfire.plots import plotting

    res = montecarlo.run(dists={"K1": "normal:rel_sd=0.1"}, n=5000, seed=1, model="spatial", progress=False)
    for draw in (plotting.plot_pattern, plotting.plot_impacts):
        ax = draw(res)
        assert any("keep='all'" in t.get_text() for t in ax.texts)
    matplotlib.pyplot.close("all")
