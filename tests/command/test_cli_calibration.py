"""The command line's calibration: trials, noise and offsets, the model comparison, a
fit's result file that replays the fit and gives simulate the fitted shooter, and the
population built from fits and drawn by the analyses."""
import json
import pathlib

import numpy as np
import pytest

import shoulderfire as sf
from measured import record, write_csv
from shoulderfire.command.cli import main

NOISE = ["--noise", "recoil=0.2mm,pitch=0.1mrad"]


@pytest.fixture(scope="module")
def records(tmp_path_factory):
    d = tmp_path_factory.mktemp("records")
    out = []
    for i, (k2, t0) in enumerate([(70.0, 0.003), (62.0, 0.001), (55.0, 0.002)]):
        out.append(str(write_csv(d / f"s{i}.csv", record(sf.Params(K2=k2), sf.Burst(rounds=5), t0, seed=i)).resolve()))
    return out


def test_a_fit_result_replays_the_fit_and_gives_simulate_the_fitted_shooter(records, tmp_path, capsys):
    fit, again, sim = tmp_path / "f.json", tmp_path / "g.json", tmp_path / "s.json"
    assert main(["fit", records[0], "--rounds", "5", *NOISE, "--json", str(fit)]) == 0
    out = capsys.readouterr().out
    assert "model: planar, passive" in out and "t0" in out and "chi-square" in out
    a = json.loads(fit.read_text())
    assert a["inputs"]["solver"]["t_end"] == pytest.approx(a["t_end"]) and a["inputs"]["solver"]["rtol"] == 1e-8
    assert abs(a["values"]["t0"] - 0.003) < 1e-4 and a["quality"]["p_value"] > 1e-3
    assert main(["fit", "--config", str(fit), "--json", str(again)]) == 0
    assert json.loads(again.read_text())["values"] == a["values"]  # the same fit, bit for bit
    assert main(["simulate", "--config", str(fit), "--json", str(sim)]) == 0
    s = json.loads(sim.read_text())
    assert s["inputs"]["params"]["K2"] == a["values"]["K2"] and s["inputs"]["burst"]["rounds"] == 5
    assert s["inputs"]["solver"]["t_end"] != a["t_end"]  # the burst's own, not the record's length
    # compare takes a fit's result file as a case: the fitted shooter too.
    cmp = tmp_path / "c.json"
    assert main(["compare", str(fit), str(fit), "--outputs", "climb_last", "--json", str(cmp)]) == 0
    case = json.loads(cmp.read_text())["inputs_of_cases"][0]
    assert case["params"]["K2"] == a["values"]["K2"] and "calibrate" not in case
    direct = sf.simulate(sf.Params(**{k: float(v) for k, v in a["fitted"]["params"].items() if k != "model"}),
                         sf.Burst(rounds=5))
    assert s["climb_last_mrad"] == pytest.approx(1e3 * direct.climb_last, rel=1e-12)


def test_trials_noise_units_and_the_model_comparison(records, tmp_path, capsys):
    assert main(["fit", records[0], records[0], "--rounds", "5", *NOISE, "--json", str(tmp_path / "j.json")]) == 0
    j = json.loads((tmp_path / "j.json").read_text())
    assert j["values"]["t0_1"] == pytest.approx(j["values"]["t0_2"], rel=1e-9)  # the same record twice
    capsys.readouterr()
    code = main(["fit", records[0], "--rounds", "5", *NOISE, "--control", "trained", "--fit",
                 "K1,C1,K2,C2,Kp_theta,Kd_theta", "--compare"])
    out = capsys.readouterr().out
    assert "Model comparison" in out and "the data support: passive" in out  # a passive shooter's record
    assert code == 0
    assert main(["fit", records[0], "--compare"]) == 2
    assert "--compare fits the passive shooter beside this one" in capsys.readouterr().err
    assert main(["fit", records[0], "--noise", "recoil=0.2in"]) == 2
    assert "one of the units ['m', 'mm']" in capsys.readouterr().err
    assert main(["fit", records[0], "--fit", "K1,Tmax_theta"]) == 2
    assert "--bound Tmax_theta=LOW:HIGH" in capsys.readouterr().err


def test_a_control_preset_on_yaw_data_takes_the_spatial_model(tmp_path, capsys):
    truth = sf.SpatialParams().with_control("novice")
    path = write_csv(tmp_path / "y.csv", record(truth, sf.Burst(rounds=3), 0.0, seed=5,
                                                channels=("recoil", "pitch", "yaw")))
    res_path = tmp_path / "y.json"
    main(["fit", str(path), "--rounds", "3", "--control", "novice", "--fit", "K1,C1,K2,C2,K3,C3",
          "--noise", "recoil=0.2mm,pitch=0.1mrad,yaw=0.1mrad", "--json", str(res_path)])
    r = json.loads(res_path.read_text())
    assert r["fitted"]["params"]["model"] == "spatial" and r["fitted"]["params"]["Kp_psi"] > 0
    assert r["fitted"]["params"]["Kp_psi"] == pytest.approx(truth.Kp_psi, rel=0.05)


@pytest.mark.filterwarnings("ignore::shoulderfire.analyses.population_fit.PopulationWarning")  # 3 shooters
def test_a_population_from_fits_feeds_the_analyses(records, tmp_path, capsys):
    fits = []
    for i, rec in enumerate(records):
        fits.append(str(tmp_path / f"f{i}.json"))
        assert main(["fit", rec, "--rounds", "5", *NOISE, "--json", fits[-1]]) == 0
    pop = tmp_path / "pop.json"
    assert main(["population", *fits, "--out", str(pop), "--bootstrap", "10"]) == 0
    assert "Population of 3 fitted shooters" in capsys.readouterr().out
    loaded = sf.inputs.population.load(pop)
    k2 = [json.loads(pathlib.Path(f).read_text())["values"]["K2"] for f in fits]
    assert np.exp(loaded.mean[loaded.names.index("K2")]) == pytest.approx(np.exp(np.mean(np.log(k2))), rel=1e-12)
    mc = tmp_path / "mc.json"
    assert main(["montecarlo", "--population", str(pop), "--n", "512", "--seed", "1", "--rounds", "5",
                 "--json", str(mc)]) == 0
    assert json.loads(mc.read_text())["population"]["kind"] == "gaussian"
    # A Parquet population made from a joint population replays it (its record holds the spec).
    pytest.importorskip("pyarrow")
    from shoulderfire.analyses import montecarlo

    pq = tmp_path / "mc.parquet"
    montecarlo.run(burst=sf.Burst(rounds=5), dists=loaded, n=256, seed=3, parquet=str(pq), progress=False)
    again = tmp_path / "again.json"
    assert main(["montecarlo", "--config", str(pq), "--json", str(again)]) == 0
    direct = montecarlo.run(burst=sf.Burst(rounds=5), dists=loaded, n=256, seed=3, progress=False)
    assert json.loads(again.read_text())["theta_end"]["mean"] == pytest.approx(direct.summary["theta_end"]["mean"],
                                                                              rel=1e-12)
    assert main(["montecarlo", "--population", str(pop), "--dist", "K1=normal:rel_sd=0.1", "--n", "8"]) == 2
    assert "not both" in capsys.readouterr().err
    assert main(["sobol", "--population", str(pop), "--n", "8"]) == 2
    assert "not independent" in capsys.readouterr().err
    assert main(["population", fits[0]]) == 2


@pytest.mark.filterwarnings("ignore::shoulderfire.analyses.calibration.CalibrationWarning")
def test_compare_says_when_neither_model_fits_and_the_fit_names_the_held_delay(tmp_path, capsys):
    """A trained shooter whose delay (0.23 s) is far from the preset's (0.15 s): fitted
    passive and with the preset's control, both fail the chi-square; the comparison still
    prefers one, and says that neither fits; the fit names the delay it held."""
    truth = sf.Params().with_control("trained").replace(tau_c=0.23)
    path = write_csv(tmp_path / "tc.csv", record(truth, sf.Burst(rounds=5), 0.002, seed=3))
    out_json = tmp_path / "tc.json"
    code = main(["fit", str(path), "--rounds", "5", *NOISE, "--control", "trained", "--fit",
                 "K1,C1,K2,C2,Kp_theta,Kd_theta", "--compare", "--json", str(out_json)])
    result = json.loads(out_json.read_text())
    assert "the aim control's delay tau_c is held at 0.15 s: fit it too" in result["misfit"]
    cmp = result["comparison"]
    assert code == 1 and cmp["preferred"] == "with control"
    assert cmp["none_fits"] is True and cmp["fails"] == {"passive": True, "with control": True}
    assert main(["fit", str(path), "--rounds", "5", *NOISE, "--control", "trained", "--fit",
                 "K1,C1,K2,C2,Kp_theta,Kd_theta", "--compare"]) == 1
    assert "the data support: with control (lowest BIC), but neither model fits" in capsys.readouterr().out
