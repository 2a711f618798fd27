"""End-to-end performance of shoulderfire from Python, one table per run.

    python benches/bench_python.py            # full run (10^7 rows included, a few minutes)
    python benches/bench_python.py --quick    # sizes capped at 10^6

Everything is measured in this one run on the same inputs: K1, K2, C1, C2 uniform
in +-50 % of Table 1 (seeded), the default burst, rtol 1e-6, atol 1e-9. The scipy
baseline is solve_ivp(RK45) on the same equations written below in plain
Python/numpy, stopping at the same pulse edges. Medians of repeated runs.
"""
from __future__ import annotations

import argparse
import json
import math
import os
import platform
import statistics
import subprocess
import sys
import time

import numpy as np
from scipy.integrate import solve_ivp

import shoulderfire as sf

RTOL, ATOL = 1e-6, 1e-9


def random_params(n: int, seed: int = 0) -> dict:
    rng = np.random.default_rng(seed)
    base = sf.Params()
    return {k: getattr(base, k) * rng.uniform(0.5, 1.5, n) for k in ("K1", "K2", "C1", "C2")}


# ----------------------------------------------------------- the scipy baseline

def scipy_theta_end(p: sf.Params, burst: sf.Burst, t_end: float = 0.3) -> float:
    """theta(t_end) - theta0 by solve_ivp(RK45), segment by segment at pulse edges."""
    g = p.g
    s0, c0 = math.sin(p.theta0), math.cos(p.theta0)
    px = p.MA * g * s0
    pt = p.MB * g * (p.L0 * c0 - p.delta0 * s0) + p.MA * g * (p.X0 * c0 - p.delta * s0)
    a22c = p.IA + p.IB + p.MA * p.delta ** 2 + p.MB * (p.L0 ** 2 + p.delta0 ** 2)
    amp, omega, tau, period = math.pi * burst.impulse / (2 * burst.duration), math.pi / burst.duration, \
        burst.duration, burst.period

    def rhs(t, y, t_shot):
        x, th, xd, thd = y
        F = amp * math.sin(omega * (t - t_shot)) if t_shot is not None else 0.0
        s, c = math.sin(th), math.cos(th)
        a22 = a22c + p.MA * x * x
        f1 = -F - p.C1 * xd + p.MA * x * thd * thd - p.K1 * (x - p.X0) - p.MA * g * s + px
        f2 = (F * p.delta_p - p.C2 * thd - 2 * p.MA * x * xd * thd - p.K2 * (th - p.theta0)
              - p.MB * g * (p.L0 * c - p.delta0 * s) - p.MA * g * (x * c - p.delta * s) + pt)
        m12 = -p.MA * p.delta
        det = p.MA * a22 - m12 * m12
        return np.array([xd, thd, (a22 * f1 - m12 * f2) / det, (p.MA * f2 - m12 * f1) / det])

    edges = sorted({0.0, t_end, *[k * period + e for k in range(burst.rounds) for e in (0.0, tau)
                                  if k * period + e < t_end]})
    y = np.array([p.X0, p.theta0, 0.0, 0.0])
    for a, b in zip(edges[:-1], edges[1:]):
        k = int((0.5 * (a + b)) // period)
        shot = k * period if k < burst.rounds and (0.5 * (a + b)) - k * period < tau else None
        sol = solve_ivp(rhs, (a, b), y, method="RK45", rtol=RTOL, atol=ATOL, args=(shot,))
        y = sol.y[:, -1]
    return y[1] - p.theta0


# ----------------------------------------------------------- measurements

def timed(fn, repeats: int) -> float:
    times = []
    for _ in range(repeats):
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
    return statistics.median(times)


def batch_rate(n: int, repeats: int = 3, threads=None, burst=None, t_end=0.3) -> float:
    cols = random_params(n)
    dt = timed(lambda: sf.simulate_batch(cols, burst, threads=threads, t_end=t_end), repeats)
    return n / dt


def mc_peak_memory(n: int) -> tuple:
    """Peak RSS (MB) and wall time of an n-sample summary Monte Carlo in a fresh process.

    Read from /proc/self/status VmHWM: ru_maxrss would carry the parent's peak
    across fork+exec on Linux."""
    code = ("import time; import shoulderfire.analyses.montecarlo as mc; t=time.perf_counter(); "
            f"mc.run(dists={{'K1':'normal:rel_sd=0.1','C2':'lognormal:rel_sd=0.2'}}, n={n}, seed=1, progress=False); "
            "w=time.perf_counter()-t; "
            "hwm=[l for l in open('/proc/self/status') if l.startswith('VmHWM')][0].split()[1]; print(w, hwm)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.split()
    return float(out[1]) / 1024.0, float(out[0])


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true", help="cap sizes at 10^6 (no 10^7 rows)")
    ap.add_argument("--scipy-n", type=int, default=20, help="trajectories in the scipy loop (default 20)")
    ap.add_argument("--json", metavar="FILE", help="also write the numbers as JSON")
    args = ap.parse_args(argv)
    top = 10 ** 6 if args.quick else 10 ** 7
    rows = []

    def row(what, value, unit, note=""):
        rows.append((what, value, unit, note))
        print(f"  {what:<46}{value:>14,.1f} {unit:<10}{note}", flush=True)

    print(f"shoulderfire {sf.__version__} on {platform.processor() or platform.machine()}, "
          f"{os.cpu_count()} CPUs, Python {platform.python_version()}; rtol {RTOL:g}, atol {ATOL:g}")
    print(f"  {'measurement':<46}{'value':>14} {'unit':<10}note")

    # shoulderfire against a scipy loop on the same inputs.
    m = args.scipy_n
    cols = random_params(m)
    params = [sf.Params(**{k: float(v[i]) for k, v in cols.items()}) for i in range(m)]
    burst = sf.Burst()
    t0 = time.perf_counter()
    ref = np.array([scipy_theta_end(p, burst) for p in params])
    scipy_rate = m / (time.perf_counter() - t0)
    ours = sf.simulate_batch(cols).theta_end
    sf_rate = batch_rate(10 ** 5, threads=None)
    row("scipy solve_ivp(RK45) loop", scipy_rate, "traj/s", f"{m} trajectories")
    row("shoulderfire simulate_batch, 10^5, all cores", sf_rate, "traj/s")
    row("ratio shoulderfire / scipy", sf_rate / scipy_rate, "x")
    diff = np.abs(ours - ref).max()
    row("max |theta_end - scipy| (both rtol 1e-6)", diff * 1e9, "nrad",
        f"= {diff / np.abs(ref).max():.1e} relative")

    # Single-call latency.
    p, b = sf.Params(), sf.Burst()
    for _ in range(200):
        sf.simulate(p, b)
    lat = timed(lambda: [sf.simulate(p, b) for _ in range(1000)], 9) / 1000
    row("single simulate() call", lat * 1e6, "us", "median of 9 x 1000")
    share = 1.0 / batch_rate(10 ** 4, threads=1)
    row("single call / one row of a 1-thread batch", lat / share, "x", f"the row {share * 1e6:.1f} us")

    # Scaling with N (2 threads).
    sizes = [10 ** k for k in range(3, int(math.log10(top)) + 1)]
    rates = {}
    for n in sizes:
        rates[n] = batch_rate(n, repeats=3 if n <= 10 ** 5 else 1)
        row(f"batch N = {n:,}", rates[n], "traj/s")

    # Threads.
    n_thr = 2 * 10 ** 5
    r1 = batch_rate(n_thr, threads=1)
    r2 = batch_rate(n_thr, threads=2)
    row(f"batch {n_thr:,} on 1 thread", r1, "traj/s")
    row(f"batch {n_thr:,} on 2 threads", r2, "traj/s", f"speed-up {r2 / r1:.2f}x")
    same = np.array_equal(sf.simulate_batch(random_params(2000), threads=1).theta_end,
                          sf.simulate_batch(random_params(2000), threads=2).theta_end)
    row("results identical on 1 and 2 threads", float(same), "bool")

    # Burst length.
    for rounds in (1, 3, 10, 30, 100):
        bb = sf.Burst(rounds=rounds)
        t_end = max(0.3, bb.shot_times[-1] + 0.1)
        r = batch_rate(20_000, burst=bb, t_end=t_end)
        row(f"rounds = {rounds} (t_end {t_end:.2f} s)", r, "traj/s", f"{r * rounds:,.0f} shots/s")

    # Monte Carlo memory.
    n_mc = top
    mem, wall = mc_peak_memory(n_mc)
    row(f"Monte Carlo {n_mc:,} (summary) peak RSS", mem, "MB", f"{wall:.1f} s, {n_mc / wall:,.0f}/s")
    raw = rates.get(n_mc) or batch_rate(n_mc, repeats=1)
    row(f"Monte Carlo / raw batch throughput at {n_mc:,}", 100.0 * (n_mc / wall) / raw, "%",
        "sampling, reductions and Python on top of the solves (target >= 90 %)")
    if args.json:
        with open(args.json, "w") as fh:
            json.dump([dict(zip(("what", "value", "unit", "note"), r)) for r in rows], fh, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
