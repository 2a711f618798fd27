"""Work-precision of shoulderfire's engine against scipy's solve_ivp, the way the
differential-equations community compares solvers: for rtol 1e-3 .. 1e-10 (atol =
rtol / 1000), the error of theta_end and of the shot angles against a reference at
rtol 1e-13, against the cost (RHS evaluations per trajectory, and trajectories per
second). diffrax (JAX, vmap, CPU) is measured too where it is installed (never in CI).

    python benches/work_precision.py [--rows 20000] [--scipy-rows 10] [--plot wp.png] [--json wp.json]

The reference is this engine's DOP853 at rtol 1e-13 (its distance from DOPRI5 at 1e-13 is
printed). The reference and every method solve the same rows (K1, K2, C1, C2 uniform in +-50 %),
the default burst, gravity compensated; scipy stops at the same pulse edges (the
independent model of tests/support/reference_model.py).
"""
from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time

import numpy as np

import shoulderfire as sf

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "tests", "support"))
from reference_model import solve_reference

RTOLS = [10.0 ** -k for k in range(3, 11)]


def rows(n: int, seed: int = 0) -> dict:
    rng = np.random.default_rng(seed)
    base = sf.Params()
    return {k: getattr(base, k) * rng.uniform(0.5, 1.5, n) for k in ("K1", "K2", "C1", "C2")}


def errors(batch, ref) -> tuple:
    """Max error of theta_end and of the shot angles (rad) over the rows."""
    return (float(np.max(np.abs(batch.theta_end - ref.theta_end))),
            float(np.max(np.abs(batch.shot_angles - ref.shot_angles))))


def same_rows_error(theta_end, ref, m: int) -> float:
    """Max error of theta_end over the first m rows (those scipy solves too)."""
    return float(np.max(np.abs(np.asarray(theta_end)[:m] - ref.theta_end[:m])))


def engine(cols: dict, ref, m: int, repeats: int = 3) -> list:
    out = []
    n = len(next(iter(cols.values())))
    for method in sf.METHODS:
        for rtol in RTOLS:
            kw = dict(rtol=rtol, atol=rtol * 1e-3, method=method)
            sf.simulate_batch({k: v[:100] for k, v in cols.items()}, **kw)  # warm
            times = []
            for _ in range(repeats):  # the median of a few runs: the machine is shared
                t = time.perf_counter()
                b = sf.simulate_batch(cols, max_steps=10**7, **kw)
                times.append(time.perf_counter() - t)
            dt = float(np.median(times))
            e_th, e_sh = errors(b, ref)
            out.append({"method": f"shoulderfire {method.upper()} (lanes)", "rtol": rtol, "err_theta_end": e_th,
                        "err_same_rows": same_rows_error(b.theta_end, ref, m), "err_shots": e_sh,
                        "nfev": float(b.nfev.mean()), "traj_per_s": n / dt})
    return out


def crossover(results: list) -> list:
    """At each DOPRI5 point, DOP853's time per trajectory for the same error (log-log
    interpolation between its points): (error, DOPRI5 s/traj, DOP853 s/traj)."""
    def curve(name):
        rs = sorted((r for r in results if r["method"].startswith(f"shoulderfire {name}")),
                    key=lambda r: r["err_theta_end"])
        return (np.log([max(r["err_theta_end"], 1e-17) for r in rs]), np.log([1 / r["traj_per_s"] for r in rs]))

    e8, t8 = curve("DOP853")
    rows = []
    for e5, t5 in zip(*curve("DOPRI5")):
        if e8[0] <= e5 <= e8[-1]:
            rows.append((float(np.exp(e5)), float(np.exp(t5)), float(np.exp(np.interp(e5, e8, t8)))))
    return rows


def scipy_methods(cols: dict, ref, m: int) -> list:
    out = []
    for method in ("RK45", "DOP853"):
        for rtol in RTOLS:
            t = time.perf_counter()
            th, nfev = [], 0
            for i in range(m):
                p = {k: float(v[i]) for k, v in cols.items()}
                y, pieces = solve_reference(p, rtol=rtol, atol=rtol * 1e-3, method=method)
                th.append(y[1])
                nfev += sum(s.nfev for s in pieces)
            dt = time.perf_counter() - t
            out.append({"method": f"scipy solve_ivp {method}", "rtol": rtol, "err_theta_end": float("nan"),
                        "err_same_rows": same_rows_error(th, ref, m), "err_shots": float("nan"),
                        "nfev": nfev / m, "traj_per_s": m / dt})
    return out


def diffrax_methods(cols: dict, ref, m: int, repeats: int = 3) -> list:
    """diffrax (JAX, vmap over the rows, CPU, float64) on the same equations (those of
    tests/support/reference_model.py, written in jax.numpy), stopping at the same pulse edges
    (`jump_ts`); [] where diffrax is not installed. Work is counted as 6 (Dopri5) or 12
    (Dopri8) evaluations per attempted step plus one per restart: diffrax reports steps,
    not evaluations. Compilation is excluded from the time."""
    try:
        import jax

        jax.config.update("jax_enable_x64", True)
        import diffrax
        import jax.numpy as jnp
    except ImportError:
        return []
    b, p = sf.Burst(), sf.Params()
    P = {k: getattr(p, k) for k in ("MA", "MB", "IA", "IB", "K1", "K2", "C1", "C2", "L0", "delta0", "X0",
                                     "delta", "delta_p", "theta0", "g")}
    shots = jnp.asarray(b.shot_times)
    edges = sorted({float(e) for t0 in b.shot_times for e in (t0, t0 + b.duration)} - {0.0})
    amp = math.pi * b.impulse / (2 * b.duration)

    def force(t):
        u = t - shots
        return jnp.sum(jnp.where((u >= 0) & (u < b.duration), amp * jnp.sin(math.pi * u / b.duration), 0.0))

    g, th0 = P["g"], P["theta0"]
    Px = P["MA"] * g * math.sin(th0)
    Pt = (P["MB"] * g * (P["L0"] * math.cos(th0) - P["delta0"] * math.sin(th0))
          + P["MA"] * g * (P["X0"] * math.cos(th0) - P["delta"] * math.sin(th0)))

    def rhs(t, y, k):
        K1, K2, C1, C2 = k
        x, th, xd, thd = y
        MA, MB, d, L0, d0 = P["MA"], P["MB"], P["delta"], P["L0"], P["delta0"]
        F = force(t)
        a11, a12 = MA, -MA * d
        a22 = P["IA"] + P["IB"] + MA * (x * x + d * d) + MB * (L0 * L0 + d0 * d0)
        f1 = -F - C1 * xd + MA * x * thd ** 2 - K1 * (x - P["X0"]) - MA * g * jnp.sin(th) + Px
        f2 = (F * P["delta_p"] - C2 * thd - 2 * MA * x * xd * thd - K2 * (th - th0)
              - MB * g * (L0 * jnp.cos(th) - d0 * jnp.sin(th)) - MA * g * (x * jnp.cos(th) - d * jnp.sin(th)) + Pt)
        det = a11 * a22 - a12 * a12
        return jnp.stack([xd, thd, (a22 * f1 - a12 * f2) / det, (a11 * f2 - a12 * f1) / det])

    ks = jnp.stack([jnp.asarray(cols[k]) for k in ("K1", "K2", "C1", "C2")], axis=1)
    y0 = jnp.array([P["X0"], th0, 0.0, 0.0])
    out = []
    for name, solver, stages in (("Dopri5", diffrax.Dopri5(), 6), ("Dopri8", diffrax.Dopri8(), 12)):
        for rtol in RTOLS:
            ctrl = diffrax.ClipStepSizeController(diffrax.PIDController(rtol=rtol, atol=rtol * 1e-3),
                                                  jump_ts=jnp.asarray(edges))

            def one(k, solver=solver, ctrl=ctrl):
                sol = diffrax.diffeqsolve(diffrax.ODETerm(rhs), solver, 0.0, 0.3, None, y0, args=k,
                                          stepsize_controller=ctrl, max_steps=200_000)
                return sol.ys[-1, 1] - th0, sol.stats["num_steps"]

            run = jax.jit(jax.vmap(one))
            th, steps = run(ks[:8])  # compile
            times = []
            for _ in range(repeats):
                t = time.perf_counter()
                th, steps = jax.block_until_ready(run(ks))
                times.append(time.perf_counter() - t)
            n = ks.shape[0]
            th = np.asarray(th)
            out.append({"method": f"diffrax {name} (vmap)", "rtol": rtol,
                        "err_theta_end": float(np.max(np.abs(th - ref.theta_end[:n]))),
                        "err_same_rows": same_rows_error(th, ref, m), "err_shots": float("nan"),
                        "nfev": float(stages * np.mean(np.asarray(steps)) + len(edges) + 1),
                        "traj_per_s": n / float(np.median(times))})
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--rows", type=int, default=20000)
    ap.add_argument("--scipy-rows", type=int, default=10)
    ap.add_argument("--diffrax-rows", type=int, default=2000, help="rows for diffrax, where installed")
    ap.add_argument("--no-diffrax", action="store_true", help="skip diffrax even where installed")
    ap.add_argument("--plot", metavar="FILE.png")
    ap.add_argument("--json", metavar="FILE")
    args = ap.parse_args(argv)
    cols = rows(args.rows)
    ref = sf.simulate_batch(cols, rtol=1e-13, atol=1e-16, max_steps=10**8, method="dop853")
    other = sf.simulate_batch(cols, rtol=1e-13, atol=1e-16, max_steps=10**8, method="dopri5")
    print(f"reference: DOP853 at rtol 1e-13; DOPRI5 at 1e-13 differs from it by at most "
          f"{np.max(np.abs(other.theta_end - ref.theta_end)):.1e} rad (theta_end)")
    m = args.scipy_rows
    results = engine(cols, ref, m) + scipy_methods(cols, ref, m)
    if not args.no_diffrax:
        results += diffrax_methods({k: v[:args.diffrax_rows] for k, v in cols.items()}, ref, m)
    print(f"errors: max over all {args.rows} rows (theta_end, shots) and over the first {m} (scipy's rows)")
    print(f"{'method':<32}{'rtol':>8}{'theta_end':>11}{f'{m} rows':>11}{'shots':>11}{'RHS/traj':>10}{'traj/s':>12}")
    for r in results:
        print(f"{r['method']:<32}{r['rtol']:>8.0e}{r['err_theta_end']:>11.2e}{r['err_same_rows']:>11.2e}"
              f"{r['err_shots']:>11.2e}{r['nfev']:>10.0f}{r['traj_per_s']:>12,.0f}")
    print("\nat the same error of theta_end, time per trajectory (DOP853 / DOPRI5 < 1: DOP853 wins):")
    for err, t5, t8 in crossover(results):
        print(f"  error {err:8.1e} rad: DOPRI5 {1e6 * t5:7.2f} us, DOP853 {1e6 * t8:7.2f} us, ratio {t8 / t5:5.2f}")
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(results, fh, indent=1)
    if args.plot:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, axes = plt.subplots(1, 2, figsize=(11, 4.2), layout="constrained")
        for method in dict.fromkeys(r["method"] for r in results):
            rs = [r for r in results if r["method"] == method]
            err = [max(r["err_same_rows"], 1e-17) for r in rs]
            axes[0].loglog(err, [r["nfev"] for r in rs], "o-", label=method)
            axes[1].loglog(err, [1.0 / r["traj_per_s"] for r in rs], "o-", label=method)
        axes[0].set_ylabel("RHS evaluations per trajectory")
        axes[1].set_ylabel("Time per trajectory (s)")
        for ax in axes:
            ax.set_xlabel(f"max error of theta_end over {m} rows vs rtol 1e-13 (rad)")
            ax.grid(True, which="both", alpha=0.3)
            ax.legend(fontsize="small")
        fig.suptitle("Work-precision: default burst, rtol 1e-3 .. 1e-10")
        fig.savefig(args.plot, dpi=120)
    return 0


if __name__ == "__main__":
    sys.exit(main())
