"""The port drive's cost against the impulse that fires the same gun at the same rate
(issue 46's bound), through the Python API, on both models: N shooters (K1, K2, C1, C2
uniform in +-50 % of Table 1), 10 automatic rounds on the carbine lower with its loads
along the path, one thread. The impulse is examples/common/rows.rs's J_C_AT_PORT_RATE, the
Rust benches' constant (tests/solve/test_port_drive.py holds it to the port's rate).

    python benches/port_drive_cost.py [N] [--pairs P]

The batches run in pairs, port and impulse side by side (which one first alternates),
timed in the process's CPU time: a shared host's speed drifts between pairs more than
within one. Prints, per model, the median and quartiles of the pairs' ratios, the median
times and the evaluations per shooter.
"""
from __future__ import annotations

import argparse
import dataclasses
import pathlib
import re
import statistics
import time

import numpy as np

import shoulderfire as sf

ROWS = pathlib.Path(__file__).resolve().parents[1] / "examples" / "common" / "rows.rs"


def impulse_at_port_rate() -> float:
    """J_c (N s) of the impulse that fires the port drive's rate, as the Rust benches name it."""
    found = re.search(r"pub const J_C_AT_PORT_RATE: f64 = ([\d.]+);", ROWS.read_text())
    if found is None:
        raise SystemExit(f"J_C_AT_PORT_RATE not found in {ROWS}")
    return float(found.group(1))


def shooters(n: int) -> dict:
    """K1, K2, C1, C2 uniform in +-50 % of Table 1 (a fixed seed: every run, the same rows)."""
    rng = np.random.default_rng(46)
    base = sf.Params()
    return {name: getattr(base, name) * (0.5 + rng.random(n)) for name in ("K1", "K2", "C1", "C2")}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("n", nargs="?", type=int, default=500, help="shooters per batch")
    ap.add_argument("--pairs", type=int, default=15, help="pairs of batches per model")
    args = ap.parse_args()
    j_c = impulse_at_port_rate()
    port = sf.OperatingGroup.preset(lower="carbine")
    impulse = dataclasses.replace(port, drive="impulse", port=None, J_c=j_c)
    groups = {"port": port, "impulse": impulse}
    rates = {k: sf.simulate(burst=sf.Burst(rounds=10, group=g)).cycle.cyclic_rate[0] for k, g in groups.items()}
    rows = shooters(args.n)
    print(f"{args.n:,} shooters, 10 automatic rounds on the carbine lower with its loads, 1 thread; the "
          f"20-inch rifle-gas port ({rates['port']:.1f} rpm for Table 1's shooter) against J_c = {j_c} N s "
          f"({rates['impulse']:.1f} rpm); {args.pairs} pairs, CPU time")
    for model in ("planar", "spatial"):
        ratios, times, nfev = [], {"port": [], "impulse": []}, {}
        for i in range(args.pairs):
            pair = {}
            for name in ("port", "impulse") if i % 2 == 0 else ("impulse", "port"):
                t0 = time.process_time()
                res = sf.simulate_batch(rows, sf.Burst(rounds=10, group=groups[name]), model=model, threads=1)
                pair[name] = time.process_time() - t0
                times[name].append(pair[name])
                nfev[name] = float(np.mean(res.nfev))
            ratios.append(pair["port"] / pair["impulse"])
        q1, q3 = np.percentile(ratios, [25, 75])
        print(f"  {model:7s} port / impulse {statistics.median(ratios):.3f} (quartiles {q1:.3f}-{q3:.3f}); "
              f"port {statistics.median(times['port']):.3f} s, impulse {statistics.median(times['impulse']):.3f} s; "
              f"evaluations per shooter {nfev['port']:,.0f} against {nfev['impulse']:,.0f} "
              f"({nfev['port'] / nfev['impulse']:.3f}x)")


if __name__ == "__main__":
    main()
