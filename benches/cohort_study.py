"""The cohort study of issue 47, through the command line: 12 shooters with known, correlated
bodies (log-normal K1, C1, K2, C2; r(K1, C1) = -0.7), 4 of them with the trained aim
control, 3 trials each at 1 kHz, trigger offsets of 0-8 ms and stated noise. Every shooter is
fitted passive (`shoulderfire fit`); `shoulderfire population` must refuse the controlled
ones by name; the population of the others (Bayesian) then bands the climb's mean and sd
(`shoulderfire band`), which must hold the true population's (a 20,000-shooter Monte Carlo
of the truth's climb).

    python benches/cohort_study.py [WORKDIR]
"""
import contextlib
import io
import json
import pathlib
import sys
import tempfile
import warnings

import numpy as np

import shoulderfire as sf
from shoulderfire.command.cli import main
from shoulderfire.inputs.population import Gaussian
from shoulderfire.metrics.outputs import At

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1] / "tests" / "support"))
from measured import record, write_csv

NAMES = ("K1", "C1", "K2", "C2")
LOG_MEAN = np.log([2000.0, 300.0, 55.0, 65.0])
SD = np.array([0.2, 0.15, 0.3, 0.2])
CORR = np.array([[1, -0.7, 0, 0], [-0.7, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1.0]])
BURST = ["--rounds", "5"]


def cli(*args: str) -> int:
    with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()) as err:
        code = main(list(args))
    if code == 2:
        print("   ", err.getvalue().strip().splitlines()[-1][:400])
    return code


def run(work: pathlib.Path) -> None:
    rng = np.random.default_rng(47)
    truth = Gaussian(NAMES, LOG_MEAN, CORR * np.outer(SD, SD), (True,) * 4)
    bodies = truth.sample(12, seed=47)
    fits = []
    for i in range(12):
        p = sf.Params(**{n: float(bodies[n][i]) for n in NAMES})
        p = p.with_control("trained") if i < 4 else p
        trials = []
        for k in range(3):
            rec = record(p, sf.Burst(rounds=5), float(rng.uniform(0.0, 0.008)), seed=100 * i + k)
            trials.append(str(write_csv(work / f"s{i}_t{k}.csv", rec)))
        fits.append(str(work / f"fit{i}.json"))
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            cli("fit", *trials, *BURST, "--noise", "recoil=0.2mm,pitch=0.1mrad", "--json", fits[-1], "--quiet")
    flagged = [f for f in fits if json.loads(pathlib.Path(f).read_text())["misfit"]]
    print(f"fits flagged by their own checks: {len(flagged)} of 12 ({', '.join(pathlib.Path(f).stem for f in flagged)};"
          " the controlled shooters are fit0-fit3)")
    pop_path = work / "pop.json"
    code = cli("population", *fits, "--method", "bayes", "--out", str(pop_path))
    print(f"population of all 12: exit {code} (2: refused, naming the flagged fits)")
    clean = [f for f in fits if f not in flagged]
    code = cli("population", *clean, "--method", "bayes", "--bootstrap", "200", "--out", str(pop_path))
    print(f"population of the {len(clean)} unflagged: exit {code}")
    batch = sf.simulate_batch(truth.sample(20000, seed=2), sf.Burst(rounds=5))
    climb = batch.output("climb_last", At.of(100.0, None))
    truth_stats = {"mean": float(np.mean(climb)), "sd": float(np.std(climb, ddof=1))}
    for stat in ("mean", "sd"):
        out = work / f"band_{stat}.json"
        cli("band", "--population", str(pop_path), *BURST, "--stat", stat, "--seed", "1", "--json", str(out))
        b = json.loads(out.read_text())["band"]
        held = b["low"] <= truth_stats[stat] <= b["high"]
        print(f"climb {stat}: population {1e3 * b['value']:.3f} mrad, 90 % band {1e3 * b['low']:.3f}-"
              f"{1e3 * b['high']:.3f}; the truth {1e3 * truth_stats[stat]:.3f} mrad: {'held' if held else 'MISSED'}"
              f" ({b['solves']} solves, smallest effective sample {b['ess']:.0f})")


if __name__ == "__main__":
    if len(sys.argv) > 1:
        run(pathlib.Path(sys.argv[1]))
    else:
        with tempfile.TemporaryDirectory() as d:
            run(pathlib.Path(d))
