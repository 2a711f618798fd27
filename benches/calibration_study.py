"""The calibration walkthrough of docs/calibration.md, end to end, on synthetic trials:
six shooters recorded at 1 kHz with sensor noise and a trigger offset, two of whom
correct their aim; each fitted, the controlled ones caught and refitted; the population
built from the fits; its Monte Carlo with and without the correlations; a mixture of
passive and trained shooters; and their P(hit) with the band of a finite population.

    python benches/calibration_study.py [OUTDIR]     (default docs/)

It prints the numbers the page quotes and writes calibration.png,
calibration_population.png and calibration_bands.png.
"""
import math
import sys
import time
import warnings
from pathlib import Path

import numpy as np

import shoulderfire as sf
from shoulderfire.analyses import montecarlo
from shoulderfire.analyses.calibration import compare_models
from shoulderfire.analyses.population_fit import population_from_fits
from shoulderfire.analyses.prediction import population_band
from shoulderfire.inputs.population import Gaussian, Mixture
from shoulderfire.plots.plotting import _pyplot

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests" / "support"))
from measured import NOISE, record

NAMES = ("K1", "C1", "K2", "C2")
BURST = sf.Burst(rounds=8)
SENSORS = {"recoil": NOISE["recoil"], "pitch": NOISE["pitch"]}
TARGET = sf.Target(width=0.5, height=1.5, dispersion_mrad=0.5)  # a standing man at 100 m


def shooters():
    """Six shooters from a population whose K2 and C2 trade off (r = -0.6); the last two
    correct their aim (the trained preset)."""
    sd = np.array([0.2, 0.15, 0.3, 0.2])
    corr = np.eye(4)
    corr[2, 3] = corr[3, 2] = -0.6
    truth = Gaussian(NAMES, np.log([2000.0, 300.0, 60.0, 65.0]), corr * np.outer(sd, sd), (True,) * 4)
    draws = truth.sample(6, seed=4)
    out = []
    for i in range(6):
        p = sf.Params(**{n: float(draws[n][i]) for n in NAMES})
        out.append(p.with_control("trained") if i >= 4 else p)
    return out


def fit_all(people):
    fits, notes = [], []
    for i, truth in enumerate(people):
        data = record(truth, BURST, t0=0.001 + 0.0006 * i, seed=i, end=0.8)
        t = time.perf_counter()
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            passive = sf.calibrate(data, burst=BURST, noise=SENSORS, progress=False)
        took = time.perf_counter() - t
        if passive.plausible:
            fits.append(passive)
            notes.append(f"S{i + 1}: passive fit, chi2/dof {passive.quality.chi2 / passive.quality.dof:.2f}, "
                         f"t0 {1e3 * passive.values['t0']:.3f} ms (true {1e3 * (0.001 + 0.0006 * i):.3f}), "
                         f"{took:.2f} s")
            continue
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", sf.CalibrationWarning)
            active = sf.calibrate(data, fit=NAMES + ("Kp_theta", "Kd_theta"),
                                  params=sf.Params().with_control("trained"), burst=BURST, noise=SENSORS,
                                  progress=False)
        cmp = compare_models({"passive": passive, "trained": active})
        notes.append(f"S{i + 1}: passive fit flagged ({len(caught)} warning(s): {str(caught[-1].message)[:90]}...); "
                     f"K2 passive {passive.values['K2']:.1f} +- {passive.stderr['K2']:.2f}, with control "
                     f"{active.values['K2']:.1f} +- {active.stderr['K2']:.1f} (true {truth.K2:.1f}); "
                     f"the comparison prefers {cmp.preferred} (dBIC {cmp.bic['passive'] - cmp.bic['trained']:.0f})")
        fits.append(active)
        if i == 4:
            figure_fit(passive, active)
    return fits, notes


def figure_fit(passive, active):
    plt = _pyplot()
    fig, axes = plt.subplots(4, 2, figsize=(11, 7.5), sharex=True, layout="constrained",
                             gridspec_kw={"height_ratios": [3, 1, 3, 1]})
    for col, res in enumerate((passive, active)):
        res.plot(axes=axes[:, col])
        axes[0, col].set_title(f"{res.model_label}: chi-square per degree "
                               f"{res.quality.chi2 / res.quality.dof:.2f}", fontsize="small")
    fig.suptitle("A trained shooter's record fitted by the passive model (left) and with the aim control (right)",
                 fontsize="small")
    return fig


def main(outdir: Path) -> None:
    people = shooters()
    t = time.perf_counter()
    fits, notes = fit_all(people)
    print(f"six fits in {time.perf_counter() - t:.1f} s")
    print("\n".join(notes))
    _pyplot().gcf().savefig(outdir / "calibration.png", dpi=110)
    _pyplot().close("all")
    pop = population_from_fits(fits, NAMES, bootstrap=200, seed=1)
    print(pop.describe())
    print("correlations:\n", np.round(pop.corr, 2))
    mc_joint = montecarlo.run(burst=BURST, dists=pop, n=8192, seed=1, progress=False)
    mc_marg = montecarlo.run(burst=BURST, dists=pop.marginals(), n=8192, seed=1, progress=False)
    sd_j, sd_m = (1e3 * m.summary["outputs"]["climb_last"]["sd"] for m in (mc_joint, mc_marg))
    print(f"climb at the last shot: sd {sd_j:.2f} mrad with the correlations, {sd_m:.2f} mrad from the marginals")
    # A mixture: two thirds passive shooters, one third trained: the same bodies, with the
    # trained preset's delay, gain and torque limit (fixed: a zero variance).
    preset = sf.Params().with_control("trained")
    control = ("tau_c", "Kp_theta", "Kd_theta", "Tmax_theta")
    k = len(NAMES)
    cov = np.zeros((k + 4, k + 4))
    cov[:k, :k] = pop.cov
    trained = Gaussian(NAMES + control, np.r_[pop.mean, [getattr(preset, c) for c in control]], cov,
                       pop.log + (False,) * 4, tuple((np.r_[m, [getattr(preset, c) for c in control]],
                                                       np.pad(c_, (0, 4))) for m, c_ in pop.replicates))
    mix = Mixture([pop, trained], [2, 1])
    band_p = population_band(pop, "hit_expected", burst=BURST, n=256, seed=2, target=TARGET)
    band_t = population_band(trained, "hit_expected", burst=BURST, n=256, seed=2, target=TARGET)
    hits_mix = montecarlo.run(burst=BURST, dists=mix, n=8192, seed=1, progress=False, target=TARGET)
    print(f"expected hits of {BURST.rounds} on a 0.5 m x 1.5 m target at 100 m: passive population {band_p.value:.2f} "
          f"(90 % band {band_p.low:.2f}-{band_p.high:.2f}), trained {band_t.value:.2f} "
          f"({band_t.low:.2f}-{band_t.high:.2f}); the mixture {hits_mix.summary['hits']['expected']:.2f}")
    figure_population(fits, pop, outdir)
    figure_bands(band_p, band_t, outdir)


def figure_population(fits, pop, outdir):
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(6.4, 5), layout="constrained")
    i, j = NAMES.index("K2"), NAMES.index("C2")
    for n, f in enumerate(fits):
        a, b = f.names.index("K2"), f.names.index("C2")
        x, y = f.values["K2"], f.values["C2"]
        ax.errorbar(x, y, xerr=f.stderr["K2"], yerr=f.stderr["C2"], fmt="o", color="C0", ms=4)
        ax.annotate(f"S{n + 1} (r {f.corr[a, b]:+.2f})", (x, y), textcoords="offset points", xytext=(5, 4),
                    fontsize="x-small")
    sub = pop.cov[np.ix_([i, j], [i, j])]
    w, v = np.linalg.eigh(sub)
    th = np.linspace(0, 2 * math.pi, 200)
    for k_sd, style in ((1, "-"), (2, "--")):
        pts = pop.mean[[i, j], None] + (v * np.sqrt(np.maximum(w, 0))) @ np.vstack([np.cos(th), np.sin(th)]) * k_sd
        ax.plot(np.exp(pts[0]), np.exp(pts[1]), style, color="C3", lw=1.2,
                label=f"population, {k_sd} sd (log space)")
    ax.set_xlabel("K2 (N m/rad)")
    ax.set_ylabel("C2 (N m s/rad)")
    ax.set_title(f"Six fitted shooters and their population (K2-C2 r = {pop.corr[i, j]:+.2f})", fontsize="small")
    ax.legend(fontsize="small")
    ax.grid(True, alpha=0.3)
    fig.savefig(outdir / "calibration_population.png", dpi=110)
    plt.close(fig)


def figure_bands(band_p, band_t, outdir):
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(6.4, 3.6), layout="constrained")
    for k, (label, b) in enumerate((("passive", band_p), ("trained", band_t))):
        ax.hist(b.draws, bins=30, alpha=0.5, color=f"C{k}", label=f"{label}: {b.value:.2f} "
                f"({100 * b.level:.0f} % band {b.low:.2f}-{b.high:.2f})")
        ax.axvline(b.value, color=f"C{k}")
    ax.set_xlabel(f"expected hits of {BURST.rounds} per burst, population mean")
    ax.set_ylabel("bootstrap replicates")
    ax.set_title("P(hit) of a population fitted from six shooters, with its band", fontsize="small")
    ax.legend(fontsize="small")
    fig.savefig(outdir / "calibration_bands.png", dpi=110)
    plt.close(fig)


if __name__ == "__main__":
    main(Path(sys.argv[1]) if len(sys.argv) > 1 else Path(__file__).resolve().parents[1] / "docs")
