"""The explorer's work budget against what its requests take (explorer/work.py's prices,
docs/explore.md's figures), by what times the shots: fixed rate, and the operating group in
automatic, semi and with the port drive.

    python benches/explorer_budget.py [--shooters N] [--repeats R]

Prints, per timing:
- the steps per round over the explorer's presets (200 shooters, K1, K2, C1, C2 lognormal
  with relative sd 0.1, 20 rounds): median, 99th percentile and most, beside the price;
- a step's cost in fixed-rate steps (N shooters of 10 rounds, 10 N at the fixed rate; the
  wall time per step over the fixed-rate batch's, on the machine's threads; medians of R),
  beside the price;
- the largest population of 40 rounds the budget admits, timed as the server solves it
  (`state.population_view`, medians of R), with the rows solved.
"""
from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

from shoulderfire.explorer import state as S
from shoulderfire.explorer import work as W
from shoulderfire.inputs.gas_port import UPPERS
from shoulderfire.inputs.mechanism import BUFFERS, GAS_SYSTEMS, LOWERS
from shoulderfire.solve.simulation import simulate_batch

#: One state per timing for the step cost and the largest admitted cloud.
TIMINGS = {"fixed": {}, "automatic": {"mode": "automatic"}, "semi": {"mode": "semi"},
           "port": {"mode": "automatic", "lower": "carbine", "upper": "16-carbine"}}


def presets() -> dict:
    """The explorer's mechanism presets, grouped by the timing that prices them."""
    lower, upper = next(iter(LOWERS)), next(iter(UPPERS))
    return {
        "fixed": [{}, {"model": "spatial"}],
        "automatic": [{"mode": "automatic"}, {"mode": "automatic", "model": "spatial"}]
        + [{"mode": "automatic", "buffer": b} for b in BUFFERS]
        + [{"mode": "automatic", "gas": g} for g in GAS_SYSTEMS],
        "semi": [{"mode": "semi"}, {"mode": "semi", "model": "spatial"}],
        "port": [{"mode": "automatic", "lower": lw, "upper": upper} for lw in LOWERS]
        + [{"mode": "automatic", "lower": lower, "upper": u} for u in UPPERS]
        + [{"mode": "automatic", "lower": lower, "upper": upper, "suppressor": "yes"}],
    }


def batch(state: dict, n: int, rounds: int):
    """n shooters about the state's, K1, K2, C1, C2 lognormal with relative sd 0.1 (the
    explorer's default cloud), solved as the explorer solves them."""
    b = S.build({**state, "rounds": rounds})
    rows = S.population_rows(b, n, 0.1)
    t0 = time.perf_counter()
    res = simulate_batch(rows, b.burst, base=b.params, method=b.method, check_plausible=False)
    return res, time.perf_counter() - t0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--shooters", type=int, default=2000, help="shooters per batch for the step cost")
    ap.add_argument("--repeats", type=int, default=3, help="timed repeats (medians)")
    args = ap.parse_args()
    print("steps per round over the presets (200 shooters, 20 rounds): median, p99, most; the price")
    for timing, states in presets().items():
        per = np.concatenate([batch(st, 200, 20)[0].nsteps / 20 for st in states])
        p50, p99, top = np.percentile(per, [50, 99, 100])
        price = W.PRICES[timing].steps_per_round
        print(f"  {timing:9s} {p50:5.1f} {p99:5.1f} {top:5.1f}   {price} ({len(states)} presets)")
    print(f"a step's cost in fixed-rate steps ({args.shooters:,} shooters, 10 rounds; medians of {args.repeats}); "
          "the price")
    per_step = {t: [] for t in TIMINGS}
    batch(TIMINGS["fixed"], args.shooters, 10)  # the thread pool's start, not timed
    for _ in range(args.repeats):
        for timing, st in TIMINGS.items():
            # A fixed-rate batch of N takes a few ms: ten times the shooters keep the
            # per-call overhead out of its time per step.
            res, seconds = batch(st, args.shooters * (10 if timing == "fixed" else 1), 10)
            per_step[timing].append(seconds / float(np.sum(res.nsteps)))
    fixed = statistics.median(per_step["fixed"])
    for timing in TIMINGS:
        cost = statistics.median(per_step[timing])
        print(f"  {timing:9s} {cost / fixed:5.1f} ({cost * 1e9:.1f} ns a step)   {W.PRICES[timing].step_cost}")
    print(f"the largest population of 40 rounds the budget admits ({W.STEP_BUDGET:,} fixed-rate steps), "
          f"solved as the server does (medians of {args.repeats})")
    for timing, st in TIMINGS.items():
        n = min(S.MAX_POPULATION, W.PRICES[timing].rows_within(40))
        times = []
        for _ in range(args.repeats):
            t0 = time.perf_counter()
            out = S.population_view({**st, "rounds": 40}, n, 0.1)
            times.append(time.perf_counter() - t0)
        print(f"  {timing:9s} {n:5,} shooters: {statistics.median(times):.2f} s, {out['solved']:,} solved"
              + (f" ({out['note']})" if out["note"] else ""))


if __name__ == "__main__":
    main()
