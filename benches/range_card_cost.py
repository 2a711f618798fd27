"""The cost of a population's range card against the plain Monte Carlo of the same
shooters: the default shooter (Table 1), 5-round bursts, K1, K2, C1, C2 normal with
relative sd 0.1, the standing silhouette, 1 mrad aim sd and 1 mrad dispersion, 12 ranges
from 50 to 600 m.

    python benches/range_card_cost.py [N] [--repeats R]

Prints the medians (s) of interleaved runs, and the best of them: the Monte Carlo alone
(solving and keeping the launch angles) and the whole range card (the same Monte Carlo, the flight tables and
the hits integrated for every shooter at every range), and their ratio.
"""
from __future__ import annotations

import argparse
import statistics
import time

import shoulderfire as sf
from shoulderfire.analyses import montecarlo
from shoulderfire.analyses.range_card import range_card
from shoulderfire.inputs.flight import ErrorBudget

DISTS = {k: {"dist": "normal", "rel_sd": 0.1} for k in ("K1", "K2", "C1", "C2")}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("n", nargs="?", type=int, default=100_000)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--wind-sd", type=float, default=0.0, help="crosswind sd (m/s); issue 38's setting: 1")
    ap.add_argument("--v0-sd", type=float, default=0.0, help="muzzle velocity sd (m/s); issue 38's setting: 8")
    args = ap.parse_args()
    burst = sf.Burst(rounds=5)
    target = sf.Target.named("standing", dispersion_mrad=1.0)
    budget = ErrorBudget(aim_sd_mrad=1.0, wind_sd=args.wind_sd, muzzle_velocity_sd=args.v0_sd)
    mc_t, card_t = [], []
    card = None
    for r in range(args.repeats):
        t0 = time.perf_counter()
        montecarlo.run(burst=burst, dists=DISTS, n=args.n, seed=r, keep="all", outputs=(), progress=False)
        mc_t.append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        card = range_card(burst=burst, ranges="50:600:50", target=target, budget=budget, dists=DISTS, n=args.n,
                          seed=r, progress=False)
        card_t.append(time.perf_counter() - t0)
    mc, rc = statistics.median(mc_t), statistics.median(card_t)
    print(f"{args.n:,} shooters, 5 rounds, 12 ranges, wind sd {args.wind_sd:g} m/s, v0 sd {args.v0_sd:g} m/s; "
          f"medians of {args.repeats} interleaved runs (best in brackets)")
    print(f"  Monte Carlo alone       {mc:8.2f} s  ({1e6 * mc / args.n:.1f} us/shooter) [{min(mc_t):.2f} s]")
    print(f"  range card (all of it)  {rc:8.2f} s  ({1e6 * rc / args.n:.1f} us/shooter) [{min(card_t):.2f} s]")
    print(f"  ratio                   {rc / mc:8.2f}  [best over best {min(card_t) / min(mc_t):.2f}]")
    assert card is not None
    print(card.report())


if __name__ == "__main__":
    main()
