"""The range card from Python, the CLI, scenario files and Monte Carlo; the hits-at-range
outputs as objectives of the analyses."""
import json

import numpy as np
import pytest

import shoulderfire as sf
from shoulderfire.analyses import montecarlo, sensitivity
from shoulderfire.analyses.range_card import range_card
from shoulderfire.command.cli import main
from shoulderfire.inputs.flight import Engagement, ErrorBudget, Flight
from shoulderfire.metrics.hits import at_range

pytest.importorskip("py_ballisticcalc")

STANDING = sf.Target.named("standing", dispersion_mrad=1.0)
BUDGET = ErrorBudget(aim_sd_mrad=1.0)


def test_one_shooters_card_is_the_integrated_hits_of_its_burst():
    burst = sf.Burst(rounds=5)
    card = range_card(burst=burst, ranges=[100.0, 300.0, 500.0], target=STANDING, budget=BUDGET)
    res = sf.simulate(burst=burst)
    eng = Engagement(target=STANDING, budget=BUDGET)
    hits, pts = at_range(eng, res.launch_angles[None], res.launch_angles_h[None], [915.0], [100.0, 300.0, 500.0])[:2]
    np.testing.assert_allclose(card.columns["any"], [h.any[0] for h in hits])
    np.testing.assert_allclose(card.distribution.sum(axis=1), 1.0, atol=1e-9)
    np.testing.assert_allclose((card.distribution * np.arange(6)).sum(axis=1), card.columns["expected"], atol=1e-6)
    # The MPI is the mean of the burst's impacts through the flight; at the zero range the
    # first shot (which leaves before the body moves) is on the drop-free aim line.
    np.testing.assert_allclose(card.columns["mpi_v"], pts[:, 0, :, 1].mean(axis=1))
    assert abs(card.columns["drop"][1]) < 1e-5
    # P(>= 1) falls with range and is above the first round's.
    assert np.all(np.diff(card.columns["any"]) < 0) and np.all(card.columns["any"] >= card.columns["first"])


def test_a_populations_card_averages_its_shooters():
    dists = {"C2": {"dist": "normal", "rel_sd": 0.2}, "K1": {"dist": "normal", "rel_sd": 0.2}}
    pop = range_card(burst=sf.Burst(rounds=3), ranges=[200.0, 400.0], target=STANDING, budget=BUDGET, dists=dists,
                     n=6, seed=5, progress=False)
    mc = montecarlo.run(burst=sf.Burst(rounds=3), dists=dists, n=6, seed=5, keep="all", outputs=(),
                           progress=False)
    singles = [range_card(sf.Params(**{k: mc.samples[k][i] for k in dists}), sf.Burst(rounds=3),
                          ranges=[200.0, 400.0], target=STANDING, budget=BUDGET) for i in range(6)]
    for key in ("first", "expected", "any", "mpi_v"):
        np.testing.assert_allclose(pop.columns[key], np.mean([c.columns[key] for c in singles], axis=0), rtol=1e-9)
    lo, hi = pop.band["any"].T
    assert np.all(lo <= pop.columns["any"]) and np.all(pop.columns["any"] <= hi)


def test_hits_at_range_are_objectives_of_oat_monte_carlo_and_optimisation():
    eng = Engagement(target=STANDING, budget=BUDGET, ranges=(200.0, 300.0))
    burst = sf.Burst(rounds=5)
    oat = sensitivity.oat(burst=burst, names=["C2"], points=3, objective="range_hit_any", target=eng,
                             progress=False)
    for c2, value in zip(oat.values["C2"], oat.curves["C2"]):
        res = sf.simulate(sf.Params(C2=c2), burst)
        hits = at_range(eng, res.launch_angles[None], res.launch_angles_h[None], [915.0], [200.0, 300.0]).hits
        assert value == pytest.approx(np.mean([h.any[0] for h in hits]), rel=1e-9)
    mc = montecarlo.run(burst=burst, dists={"C2": "normal:rel_sd=0.1"}, n=64, seed=1, target=eng,
                           outputs=("range_hit_any", "range_hit_first"), progress=False)
    assert 0.0 < mc.summary["outputs"]["range_hit_any"]["mean"] < 1.0
    with pytest.raises(sf.InputError, match="flight"):
        sensitivity.oat(names=["C2"], points=3, objective="range_hit_any", target=STANDING, progress=False)


def test_the_cli_prints_writes_and_reproduces_the_card(tmp_path, capsys):
    out, csv_path, png = tmp_path / "card.json", tmp_path / "card.csv", tmp_path / "card.png"
    args = ["range-card", "--rounds", "5", "--aim-sd", "1", "--dispersion", "1", "--ranges", "100:500:200",
            "--crosswind", "2", "--zero-range", "200", "-q"]
    assert main(args + ["--json", str(out), "--csv", str(csv_path), "--plot", str(png)]) == 0
    text = capsys.readouterr().out
    assert "standing silhouette" in text and "P(>=1)" in text
    record = json.loads(out.read_text())
    assert [r["range_m"] for r in record["rows"]] == [100.0, 300.0, 500.0]
    assert record["inputs"]["flight"]["zero_range"] == 200.0 and record["inputs"]["budget"]["aim_sd_mrad"] == 1.0
    first, head, row = csv_path.read_text().splitlines()[:3]
    assert first.startswith("# shoulderfire: ") and json.loads(first[16:])["inputs"] == record["inputs"]
    assert head.startswith("range (m),") and "drift (m)" in head
    # Every digit: the CSV's values are the JSON's, exactly.
    cols = head.split(",")
    assert float(row.split(",")[cols.index("any")]) == record["rows"][0]["any"]
    assert png.stat().st_size > 10_000
    # The result file is a scenario: it reproduces the card.
    again = tmp_path / "again.json"
    assert main(["range-card", "--config", str(out), "-q", "--json", str(again)]) == 0
    assert json.loads(again.read_text())["rows"] == record["rows"]
    direct = range_card(burst=sf.Burst(rounds=5), ranges=[100.0, 300.0, 500.0], target=STANDING, budget=BUDGET,
                        flight=Flight(crosswind=2.0, zero_range=200.0))
    np.testing.assert_allclose([r["any"] for r in record["rows"]], direct.columns["any"], rtol=1e-12)


def test_a_scenario_file_gives_the_flight_and_the_budget(tmp_path, capsys):
    cfg = tmp_path / "s.toml"
    cfg.write_text('[burst]\nrounds = 3\n[target]\nname = "kneeling"\ndispersion_mrad = 0.5\n'
                   '[flight]\nbullet = "7.62x51-M80"\nzero_range = 250.0\nsights = "range"\n'
                   '[budget]\naim_sd_mrad = 0.7\nwind_sd = 1.0\n["range-card"]\nranges = "100,300"\n')
    assert main(["range-card", "--config", str(cfg), "--json", "-", "-q"]) == 0
    record = json.loads(capsys.readouterr().out)
    want = range_card(burst=sf.Burst(rounds=3), ranges=[100.0, 300.0],
                      target=sf.Target.named("kneeling", dispersion_mrad=0.5),
                      flight=Flight(bullet="7.62x51-M80", zero_range=250.0), sights="range",
                      budget=ErrorBudget(aim_sd_mrad=0.7, wind_sd=1.0))
    np.testing.assert_allclose([r["any"] for r in record["rows"]], want.columns["any"], rtol=1e-12)


@pytest.mark.parametrize("args, message", [
    (["--ranges", "-100:300:100"], "ranges"), (["--target", "prone"], "invalid choice"),
    (["--sight-height", "2"], "sight_height"), (["--zero-range", "-5"], "zero_range"),
    (["--aim-sd", "-1"], "aim_sd_mrad"),
])
def test_bad_range_card_options_are_named(args, message, capsys):
    assert main(["range-card", "-q"] + args) != 0
    assert message in capsys.readouterr().err


def test_what_a_designer_reads_names_signs_units_and_the_wind():
    """The card's offsets with their sign and both axes, the plot's title with the wind and
    the zero's unit, its dashed line as the hit fraction it is."""
    pytest.importorskip("matplotlib")
    card = range_card(burst=sf.Burst(rounds=3), ranges=[50.0, 300.0, 500.0], target=STANDING, budget=BUDGET,
                      flight=Flight(crosswind=3.0), progress=False)
    text = card.report()
    assert "POA v" in text and "POA h" in text and "+ up, + right" in text
    line = next(ln for ln in text.splitlines() if ln.strip().startswith("500"))
    assert f"{card.columns['drift'][-1]:.3f}" in line and card.columns["drift"][-1] > 0  # drifts right in +3 m/s
    assert card.columns["drop"][-1] < 0  # below the point of aim past the 300 m zero: the sign is the offset's
    ax = card.plot()
    title = ax.get_title()
    assert "wind +3 m/s" in title and "zeroed at 300 m" in title
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert any(lab.startswith("hit fraction") for lab in labels) and "hit fraction" in ax.get_ylabel()
    np.testing.assert_allclose(ax.get_lines()[-1].get_ydata(), card.columns["expected"] / 3, rtol=1e-15)
    import matplotlib.pyplot as plt

    plt.close(ax.figure)


def test_a_planar_card_says_its_group_is_vertical_only():
    burst = sf.Burst(rounds=3)
    planar = range_card(burst=burst, ranges=[100.0, 300.0], target=STANDING, budget=BUDGET, progress=False)
    spatial = range_card(burst=burst, ranges=[100.0, 300.0], target=STANDING, budget=BUDGET, progress=False,
                         model="spatial")
    assert any("vertical spread only" in n for n in planar.notes) and "vertical spread only" in planar.report()
    assert not any("vertical spread only" in n for n in spatial.notes)
    # What the note claims: with no yaw the planar ES is the spread of the mean impacts' v.
    res = sf.simulate(burst=burst)
    pts = at_range(Engagement(target=STANDING, budget=BUDGET), res.launch_angles[None], res.launch_angles_h[None],
                   [915.0], [100.0, 300.0])[1][:, 0]
    np.testing.assert_allclose(planar.columns["extreme_spread"], np.ptp(pts[..., 1], axis=1), rtol=1e-6)


def test_a_joint_populations_card_averages_the_shooters_it_draws():
    """A correlated population (a Gaussian in log space) and a table of shooters: the card
    is the mean of the drawn shooters' own cards."""
    from shoulderfire.inputs.population import Empirical, Gaussian

    gauss = Gaussian(("K2", "C2"), np.log([55.0, 65.0]), [[0.04, -0.03], [-0.03, 0.04]], (True, True))
    table = Empirical(("K1", "K2"), [[1800.0, 50.0], [2400.0, 70.0]])
    for pop_in in (gauss, table):
        card = range_card(burst=sf.Burst(rounds=3), ranges=[200.0, 400.0], target=STANDING, budget=BUDGET,
                          dists=pop_in, n=5, seed=2, progress=False)
        mc = montecarlo.run(burst=sf.Burst(rounds=3), dists=pop_in, n=5, seed=2, keep="all", outputs=(),
                            progress=False)
        singles = [range_card(sf.Params(**{k: mc.samples[k][i] for k in pop_in.names}), sf.Burst(rounds=3),
                              ranges=[200.0, 400.0], target=STANDING, budget=BUDGET) for i in range(5)]
        for key in ("first", "expected", "any"):
            np.testing.assert_allclose(card.columns[key], np.mean([c.columns[key] for c in singles], axis=0),
                                       rtol=1e-9)
