"""The cost of the shooter's delayed aim control in a batch: the same shooters passive
and with the `trained` preset, same run, both models, 3- and 10-round bursts.

    python benches/control_cost.py [N] [--method dop853]

K1, K2, C1, C2 uniform in +-50 % of Table 1 (seeded); medians of interleaved runs.
"""
from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

import shoulderfire as sf


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("n", nargs="?", type=int, default=20000)
    ap.add_argument("--method", default="dopri5", choices=sf.METHODS)
    ap.add_argument("--repeats", type=int, default=5)
    args = ap.parse_args()
    rng = np.random.default_rng(1)
    print(f"{'model':8s} {'rounds':>6s}  {'passive us/traj':>15s}  {'controlled us/traj':>18s}  {'ratio':>5s}  steps")
    for model in ("planar", "spatial"):
        base = sf.MODELS[model]()
        passive = np.tile(base.to_array(), (args.n, 1))
        controlled = np.tile(base.with_control("trained").to_array(), (args.n, 1))
        for name in ("K1", "K2", "C1", "C2"):
            i = base.FIELDS.index(name)
            passive[:, i] = controlled[:, i] = getattr(base, name) * rng.uniform(0.5, 1.5, args.n)
        for rounds in (3, 10):
            burst = sf.Burst(rounds=rounds)
            times: dict = {"passive": [], "controlled": []}
            steps = {}
            for _ in range(args.repeats):
                for key, rows in (("passive", passive), ("controlled", controlled)):
                    t0 = time.perf_counter()
                    out = sf.simulate_batch(rows, burst, model=model, method=args.method)
                    times[key].append(time.perf_counter() - t0)
                    steps[key] = float(out.nsteps.mean())
            p, c = (statistics.median(times[k]) for k in ("passive", "controlled"))
            print(f"{model:8s} {rounds:6d}  {1e6 * p / args.n:15.2f}  {1e6 * c / args.n:18.2f}  {c / p:5.2f}  "
                  f"{steps['passive']:.0f} -> {steps['controlled']:.0f}")


if __name__ == "__main__":
    main()
