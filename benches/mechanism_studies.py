"""The operating group's studies for docs/mechanism.md: the emergent rate against the buffer
and the gas, the designer's buffer question, and the fire modes against doctrine. Prints
the tables the page quotes and writes its figures.

    python benches/mechanism_studies.py [--outdir docs] [--quick]
"""
from __future__ import annotations

import argparse
import time

import numpy as np

import shoulderfire as sf
from shoulderfire.analyses.optimization import optimize
from shoulderfire.inputs.mechanism import BUFFERS, OUNCE

POPULATION = {n: {"dist": "normal", "rel_sd": 0.1} for n in ("K1", "K2", "C1", "C2")}
RATE_FLOOR = 700.0


def rates(group_values, rounds=5):
    """The cyclic rate (rpm) of the default shooter for each value of one group field."""
    (name, values), = group_values.items()
    b = sf.simulate_batch({"K1": np.full(len(values), 2000.0)}, sf.Burst(rounds=rounds, group=sf.OperatingGroup()),
                          burst_values={name: np.asarray(values, float)})
    return b.cycle.cyclic_rate


def rate_study(plt, outdir):
    m = np.linspace(0.36, 0.66, 31)
    j = np.linspace(2.0, 3.4, 57)
    rm, rj = rates({"m_c": m}), rates({"J_c": j})
    print("\n## The rate against the buffer (default shooter, 5 rounds)")
    for name, preset in BUFFERS.items():
        r = sf.simulate(burst=sf.Burst(rounds=5, group=sf.OperatingGroup.preset(name)))
        print(f"  {name:8s} m_c {preset.fields['m_c']:.4f} kg  {r.cycle.cyclic_rate[0]:7.1f} rpm")
    fit = np.polyfit(np.log(m), np.log(rm), 1)
    print(f"  rate ~ m_c^{fit[0]:.3f} over {m[0]:.2f}-{m[-1]:.2f} kg")
    presets = np.array([p.fields["m_c"] for p in BUFFERS.values()])
    fit = np.polyfit(np.log(presets), np.log(np.interp(presets, m, rm)), 1)
    print(f"  rate ~ m_c^{fit[0]:.3f} over the presets (MODEL.md: -0.94)")
    cases = [("carbine buffer, rifle gas (measured 771)", sf.OperatingGroup.preset("carbine", "rifle")),
             ("carbine buffer, carbine gas (measured 1029)", sf.OperatingGroup.preset("carbine", "carbine")),
             ("rifle buffer, carbine gas J_c 3.2", sf.OperatingGroup(J_c=3.2))]
    for label, group in cases:
        r = sf.simulate(burst=sf.Burst(rounds=5, group=group))
        print(f"  {label:45s} {r.cycle.cyclic_rate[0]:7.1f} rpm")
    fig, ax = plt.subplots(1, 2, figsize=(10, 3.8), layout="constrained")
    ax[0].plot(1e3 * m, rm, "-", color="#1f5fa8")
    for name, preset in BUFFERS.items():
        mc = preset.fields["m_c"]
        ax[0].plot(1e3 * mc, np.interp(mc, m, rm), "o", color="#c0392b")
        ax[0].annotate(name, (1e3 * mc, np.interp(mc, m, rm)), textcoords="offset points", xytext=(4, 4))
    ax[0].axhspan(700, 950, color="0.9", zorder=0, label="M16/M4 published 700-950 rpm")
    ax[0].set(xlabel="moving mass m_c: carrier group + buffer (g)", ylabel="cyclic rate (rpm)",
              title="The rate against the buffer")
    ax[0].legend(loc="upper right")
    ax[1].plot(j, rj, "-", color="#1f5fa8")
    ax[1].set(xlabel="gas drive impulse J_c (N s)", ylabel="cyclic rate (rpm)",
              title="...and against the gas: not monotonic")
    fig.savefig(f"{outdir}/mechanism_rate.png", dpi=110)


def history_figure(plt, outdir):
    res = sf.simulate(burst=sf.Burst(rounds=5, group=sf.OperatingGroup()), t_eval=np.linspace(0, 0.4, 4001))
    fig, ax = plt.subplots(1, 3, figsize=(12, 3.6), layout="constrained")
    shots = 1e3 * res.cycle.shot_times[0]
    for a in ax:
        for s in shots:
            a.axvline(s, color="0.85", lw=0.8)
    ax[0].plot(1e3 * res.t, 1e3 * res.s, color="#1f5fa8")
    ax[0].axhline(1e3 * res.burst.group.s_max, color="#c0392b", ls="--", lw=0.8, label="buffer s_max")
    ax[0].axhline(1e3 * res.burst.group.s_feed, color="#27ae60", ls=":", lw=0.8, label="feed s_feed")
    ax[0].set(xlabel="t (ms)", ylabel="carrier travel s (mm)", title="The carrier cycles")
    ax[0].legend(loc="lower right", fontsize=8)
    ax[1].plot(1e3 * res.t, res.shoulder_force, color="#1f5fa8")
    ax[1].set(xlabel="t (ms)", ylabel="shoulder force (N)", title="The shoulder feels the mechanism")
    ax[2].plot(1e3 * res.t, 1e3 * res.pitch, color="#1f5fa8")
    ax[2].set(xlabel="t (ms)", ylabel="pitch (mrad)", title=f"5 rounds at {res.cycle.cyclic_rate[0]:.0f} rpm")
    fig.savefig(f"{outdir}/mechanism.png", dpi=110)


def objective(batch):
    """10-round climb at the last shot (rad), plus a penalty below the rate floor and for a short-stroke."""
    climb = np.abs(sf.OUTPUTS["climb_last"](batch))
    rate = batch.cycle.cyclic_rate
    short = batch.cycle.outcome != 0
    penalty = np.where(short | ~np.isfinite(rate), 1.0, np.maximum(0.0, RATE_FLOOR - rate) / RATE_FLOOR)
    return climb + 0.1 * penalty


def buffer_question(plt, outdir, quick):
    print("\n## The designer's question: m_c and k_s for rate >= 700 rpm and the least 10-round climb")
    vary = {"m_c": (0.40, 0.70), "k_s": (250.0, 600.0)}
    burst = sf.Burst(rounds=10, group=sf.OperatingGroup())
    n = 16 if quick else 48
    fig, ax = plt.subplots(1, 2, figsize=(11, 4.2), layout="constrained")
    m = np.linspace(*vary["m_c"], 13)
    k = np.linspace(*vary["k_s"], 11)
    mm, kk = np.meshgrid(m, k)
    for i, (label, params) in enumerate([("passive", sf.Params()), ("trained", sf.Params().with_control("trained"))]):
        t = time.perf_counter()
        res = optimize(objective, vary=vary, params=params, burst=burst,
                       robust={"dists": POPULATION, "n": n, "seed": 1}, seed=3, maxiter=8 if quick else 25,
                       popsize=6 if quick else 10, progress=False)
        grid = sf.simulate_batch({"K1": np.full(mm.size, params.K1)}, burst, base=params,
                                 burst_values={"m_c": mm.ravel(), "k_s": kk.ravel()})
        fired = grid.cycle.rounds_fired.reshape(mm.shape) == burst.rounds
        climb = np.where(fired, 1e3 * np.abs(sf.OUTPUTS["climb_last"](grid)).reshape(mm.shape), np.nan)
        rate = grid.cycle.cyclic_rate.reshape(mm.shape)
        print(f"  {label}: {np.count_nonzero(~fired)} of {fired.size} grid designs short-stroke")
        best = sf.simulate(params, burst.replace(**res.values))
        print(f"  {label}: m_c {res.values['m_c']:.3f} kg, k_s {res.values['k_s']:.0f} N/m -> population mean "
              f"objective {1e3 * res.fun:.2f} mrad; the default shooter there {best.cycle.cyclic_rate[0]:.0f} rpm, "
              f"climb {1e3 * best.climb_last:.2f} mrad (defaults: 857 rpm, "
              f"{1e3 * sf.simulate(params, burst).climb_last:.2f} mrad); on bounds {res.on_bounds()}; "
              f"{time.perf_counter() - t:.0f} s")
        ax[i].contourf(1e3 * mm, kk, np.where(fired, np.nan, 1.0), levels=[0.5, 1.5], colors="0.8", hatches=["//"])
        ax[i].text(680, 580, "short-stroke", ha="right", va="top", fontsize=9)
        cs = ax[i].contourf(1e3 * mm, kk, climb, levels=12, cmap="viridis")
        fig.colorbar(cs, ax=ax[i], label="climb at the 10th shot (mrad)")
        cr = ax[i].contour(1e3 * mm, kk, rate, levels=[700, 800, 900, 1000], colors="w", linewidths=0.8)
        ax[i].clabel(cr, fmt="%d rpm", fontsize=8)
        ax[i].plot(1e3 * res.values["m_c"], res.values["k_s"], "r*", ms=14, label="optimum (population)")
        ax[i].plot(470, 400, "wo", ms=6, label="default")
        ax[i].set(xlabel="moving mass m_c (g)", ylabel="action spring k_s (N/m)", title=f"{label} shooter")
        ax[i].legend(loc="lower left", fontsize=8)
    fig.savefig(f"{outdir}/mechanism_buffer.png", dpi=110)


def fire_modes(plt, outdir):
    print("\n## Fire modes against doctrine: 10 rounds at a standing silhouette, 1 mrad dispersion, "
          "1 mrad aim error per burst")
    target = sf.Target.named("standing", dispersion_mrad=1.0)
    ranges = np.array([25, 50, 100, 150, 200, 300], float)
    rows = []
    fig, ax = plt.subplots(1, 2, figsize=(11, 4), layout="constrained")
    for shooter, params in [("passive", sf.Params()), ("trained", sf.Params().with_control("trained"))]:
        for mode, group in [("automatic", sf.OperatingGroup()),
                            ("semi 4/s", sf.OperatingGroup(mode="semi", pull_interval=0.25))]:
            res = sf.simulate(params, sf.Burst(rounds=10, group=group))
            duration = 10 * (60.0 / res.cycle.cyclic_rate[0] if mode == "automatic" else 0.25)
            hits = np.array([res.hit_statistics(target, r, aim_sd_mrad=1.0)["expected"] for r in ranges])
            rows.append((shooter, mode, res.cycle.cyclic_rate[0], duration, hits))
            style = "-" if mode == "automatic" else "--"
            color = "#1f5fa8" if shooter == "passive" else "#c0392b"
            ax[0].plot(ranges, hits / 10, style, color=color, label=f"{shooter}, {mode}")
            ax[1].plot(ranges, hits / duration, style, color=color, label=f"{shooter}, {mode}")
    for shooter, mode, rate, duration, hits in rows:
        per_round = " ".join(f"{h / 10:.3f}" for h in hits)
        per_second = " ".join(f"{h / duration:.2f}" for h in hits)
        print(f"  {shooter:8s} {mode:10s} {rate:6.0f} rpm, {duration:.2f} s: hits per round {per_round}; "
              f"per second {per_second}")
    print("  ranges (m): " + " ".join(f"{r:g}" for r in ranges))
    ax[0].set(xlabel="range (m)", ylabel="expected hits per round", title="Per round")
    ax[1].set(xlabel="range (m)", ylabel="expected hits per second", title="Per second")
    ax[0].legend(fontsize=8)
    fig.savefig(f"{outdir}/mechanism_modes.png", dpi=110)


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--outdir", default="docs")
    ap.add_argument("--quick", action="store_true", help="smaller populations and searches")
    args = ap.parse_args()
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    history_figure(plt, args.outdir)
    rate_study(plt, args.outdir)
    buffer_question(plt, args.outdir, args.quick)
    fire_modes(plt, args.outdir)
    seven = sf.simulate(burst=sf.Burst(rounds=5, group=sf.OperatingGroup(m_c=(11.5 + 7) * OUNCE)))
    print(f"\nthe 7 oz buffer ({(11.5 + 7) * OUNCE:.4f} kg): {seven.cycle.cyclic_rate[0]:.0f} rpm")


if __name__ == "__main__":
    main()
