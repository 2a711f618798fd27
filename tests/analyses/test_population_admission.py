"""A population admits only fits that passed their own checks, of one model and one set of
fields (python/shoulderfire/analyses/population_admission.py): a flagged fit is refused by
name, or admitted by name and recorded, from results and from their files alike."""
import json
import pathlib
import warnings

import numpy as np
import pytest

import shoulderfire as sf
from measured import record, write_csv
from shoulderfire.analyses.calibration import CalibrationWarning
from shoulderfire.analyses.population_admission import admit, fit_flags
from shoulderfire.command.cli import main

CLEAN = {"success": True, "misfit": "", "quality": {"systematic": []}, "at_bound": {}, "identifiable": True,
         "model": "planar, passive"}
FIELDS = ["K1", "C1", "K2", "C2", "t0"]


@pytest.mark.parametrize("change, words", [
    ({"success": False, "message": "stopped: the evaluation limit"}, "did not converge"),
    ({"misfit": "chi-square 4423 on 1037 degrees of freedom"}, "misfit: chi-square 4423"),
    ({"quality": {"systematic": ["pitch"]}}, "systematic residuals (runs test) in pitch"),
    ({"at_bound": {"K2": "high"}}, "on a bound of the search: K2 (high)"),
    ({"identifiable": False}, "not identifiable"),
    ({"values": {"K1": 2000.0, "K2": 0.96, "t0": 0.001}}, "outside the plausible range (a unit slip?): K2 = 0.96"),
    ({"values": {"K1": 2.0e7}}, "K1 = 2e+07 N/m"),
    ({"profiles": {"tau_c": {"disagrees": True}}}, "Wald interval of tau_c is more than 30 % off"),
])
def test_each_check_a_fit_records_flags_it(change, words):
    assert fit_flags(CLEAN) == []
    flags = fit_flags({**CLEAN, **change})
    assert len(flags) == 1 and words in flags[0]


def test_flagged_fits_are_refused_by_name_unless_admitted():
    fits = [(f"f{i}", FIELDS, dict(CLEAN)) for i in range(4)]
    fits[1] = ("f1", FIELDS, {**CLEAN, "at_bound": {"C2": "low"}})
    fits[2] = ("f2", FIELDS, {**CLEAN, "model": "planar, with the aim control"})
    fits[3] = ("f3", ["K1", "C1", "t0"], dict(CLEAN))
    with pytest.raises(sf.InputError) as err:
        admit(fits)
    text = str(err.value)
    assert "3 of the 4 fits" in text and "f1: on a bound" in text and "accept_flagged" in text
    assert "f2: model 'planar, with the aim control' against the others' 'planar, passive'" in text
    assert "f3: fitted C1, K1 against the others' C1, C2, K1, K2" in text
    with pytest.raises(sf.InputError, match="f3"):
        admit(fits, accept_flagged=["f1", "f2"])
    admitted = admit(fits, accept_flagged=["f1", "f2", "f3"])
    assert set(admitted) == {"f1", "f2", "f3"} and "C2 (low)" in admitted["f1"][0]
    with pytest.raises(sf.InputError, match="not among the fits"):
        admit(fits, accept_flagged=["nobody"])
    assert admit([(f"f{i}", FIELDS, dict(CLEAN)) for i in range(3)]) == {}


@pytest.fixture(scope="module")
def fit_files(tmp_path_factory):
    """Three passive shooters fitted clean and a trained one fitted as passive (flagged:
    its pitch residuals are systematic), by the command line."""
    d = tmp_path_factory.mktemp("admission")
    noise = ["--noise", "recoil=0.2mm,pitch=0.1mrad"]
    shooters = [sf.Params(K2=70.0), sf.Params(K2=62.0), sf.Params(K2=55.0), sf.Params().with_control("trained")]
    out = []
    for i, p in enumerate(shooters):
        csv = write_csv(d / f"s{i}.csv", record(p, sf.Burst(rounds=5), 0.002, seed=i))
        out.append(str(d / f"fit{i}.json"))
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", CalibrationWarning)  # the trained shooter's misfit
            main(["fit", str(csv), "--rounds", "5", *noise, "--json", out[-1], "--quiet"])
    return out


@pytest.mark.filterwarnings("ignore::shoulderfire.analyses.population_fit.PopulationWarning")
def test_the_population_command_refuses_a_flagged_fit_file_and_records_one_admitted(fit_files, tmp_path, capsys):
    flagged = json.loads(pathlib.Path(fit_files[3]).read_text())
    assert fit_flags(flagged) and not any(fit_flags(json.loads(pathlib.Path(f).read_text())) for f in fit_files[:3])
    assert main(["population", *fit_files, "--bootstrap", "5"]) == 2
    err = capsys.readouterr().err
    assert fit_files[3] in err and "misfit" in err and fit_files[0] not in err.split("checks")[1]
    assert main(["population", *fit_files, "--bootstrap", "5", "--accept-flagged", "nobody"]) == 2
    assert "no fit given is 'nobody'" in capsys.readouterr().err
    pop_path = tmp_path / "pop.json"
    assert main(["population", *fit_files, "--bootstrap", "5", "--accept-flagged", "fit3",
                 "--out", str(pop_path)]) == 0
    assert f"admitted by --accept-flagged: {fit_files[3]}" in capsys.readouterr().out
    made = sf.inputs.population.load(pop_path).provenance
    assert list(made["admitted_flagged"]) == [fit_files[3]] and made["method"] == "bootstrap"
    assert [f["source"] for f in made["fits"]] == fit_files and all(len(f["sha256"]) == 64 for f in made["fits"])
    # Without the flagged shooter: the three clean ones, nothing admitted by name.
    assert main(["population", *fit_files[:3], "--bootstrap", "5", "--out", str(pop_path)]) == 0
    assert sf.inputs.population.load(pop_path).provenance["admitted_flagged"] == {}


@pytest.mark.filterwarnings("ignore::shoulderfire.analyses.population_fit.PopulationWarning")
def test_population_from_fits_refuses_a_flagged_result_by_its_index():
    from shoulderfire.analyses.population_fit import population_from_fits

    class Fit:  # the part of a CalibrationResult a population reads
        def __init__(self, k2, **rec):
            self.names = ("K1", "K2")
            self.values = {"K1": 2000.0, "K2": k2}
            self.cov = np.diag([100.0, 1.0])
            self.offsets = {}
            self._rec = {**CLEAN, **rec}

        def to_dict(self):  # as CalibrationResult.to_dict: its values and covariance, and its checks
            return {**self._rec, "values": self.values, "cov": self.cov.tolist()}

    fits = [Fit(50.0), Fit(60.0), Fit(70.0, misfit="pitch: systematic residuals")]
    with pytest.raises(sf.InputError, match=r"`fits\[2\]`: misfit"):
        population_from_fits(fits, bootstrap=0)
    pop = population_from_fits(fits, bootstrap=0, accept_flagged=[2])
    assert list(pop.provenance["admitted_flagged"]) == ["`fits[2]`"]


@pytest.mark.filterwarnings("ignore::shoulderfire.analyses.population_fit.PopulationWarning")
def test_the_band_command_gives_population_band_and_montecarlo_says_it_ignores_the_replicates(tmp_path, capsys):
    """`shoulderfire band` is population_band on the command line (the same numbers), and a
    Monte Carlo of a population with replicates says it draws from the estimate only."""
    from shoulderfire.analyses.population_fit import population_from_estimates
    from shoulderfire.analyses.prediction import population_band

    rng = np.random.default_rng(5)
    est = np.exp(np.log([2000.0, 300.0, 60.0, 65.0]) + rng.normal(0, 0.2, (12, 4)))
    covs = np.array([np.diag((0.05 * e) ** 2) for e in est])
    pop = population_from_estimates(("K1", "C1", "K2", "C2"), est, covs, bootstrap=40, seed=1)
    path = tmp_path / "pop.json"
    pop.save(path)
    out = tmp_path / "band.json"
    assert main(["band", "--population", str(path), "--rounds", "3", "--stat", "sd", "--pool", "2048", "--seed", "4",
                 "--json", str(out)]) == 0
    got = json.loads(out.read_text())["band"]
    direct = population_band(pop, "climb_last", burst=sf.Burst(rounds=3), stat="sd", pool=2048, seed=4)
    assert got["value"] == direct.value and got["low"] == direct.low and got["high"] == direct.high
    assert got["output"] == "sd of climb_last" and got["solves"] == direct.solves
    capsys.readouterr()
    assert main(["band", "--population", str(path), "--rounds", "3", "--seed", "4"]) == 0
    text = capsys.readouterr().out
    assert "mean of climb_last over the population" in text and "over its 40 replicates" in text
    assert main(["band", "--rounds", "3"]) == 2
    assert "give --population" in capsys.readouterr().err
    assert main(["montecarlo", "--population", str(path), "--n", "64", "--seed", "1", "--rounds", "3"]) == 0
    assert "its 40 replicates are not used here" in capsys.readouterr().out


@pytest.mark.filterwarnings("ignore::shoulderfire.analyses.population_fit.PopulationWarning")
def test_a_population_replays_from_its_file_its_result_or_a_scenario_file(fit_files, tmp_path, capsys):
    """population --config takes its --out file, its --json result or a [population] table,
    and builds the same population bit for bit; a fit file changed since is refused."""
    out, res = tmp_path / "pop.json", tmp_path / "res.json"
    args = [*fit_files, "--bootstrap", "7", "--seed", "3", "--accept-flagged", "fit3"]
    assert main(["population", *args, "--out", str(out), "--json", str(res)]) == 0
    first = sf.inputs.population.load(out)
    toml = tmp_path / "pop.toml"
    toml.write_text("[population]\nfits = [" + ", ".join(f'"{f}"' for f in fit_files) + "]\nbootstrap = 7\n"
                    'seed = 3\naccept_flagged = ["fit3"]\n')
    for source in (out, res, toml):
        again = tmp_path / f"again_{source.stem}.json"
        assert main(["population", "--config", str(source), "--out", str(again)]) == 0, source
        pop = sf.inputs.population.load(again)
        assert np.array_equal(pop.mean, first.mean) and np.array_equal(pop.cov, first.cov)
        assert all(np.array_equal(a[1], b[1]) for a, b in zip(pop.replicates, first.replicates))
        assert len(pop.replicates) == 7 and pop.provenance["inputs"]["seed"] == 3
    # A command-line option beats the recorded one.
    assert main(["population", "--config", str(out), "--seed", "4", "--out", str(tmp_path / "s4.json")]) == 0
    assert sf.inputs.population.load(tmp_path / "s4.json").provenance["seed"] == 4
    capsys.readouterr()
    changed = pathlib.Path(fit_files[0])
    saved = changed.read_bytes()
    try:
        changed.write_bytes(saved + b"\n")
        assert main(["population", "--config", str(out)]) == 2
        assert f"its fit {fit_files[0]} is changed" in capsys.readouterr().err
    finally:
        changed.write_bytes(saved)
