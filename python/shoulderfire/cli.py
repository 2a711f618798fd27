"""The command line::

    shoulderfire simulate | sensitivity | montecarlo | sobol | morris | fit | optimize | paper

``main(argv) -> int`` never raises for a user error: it prints one line on
stderr and returns 2. Values come from the defaults, then ``--config FILE.toml``,
then the options given.
"""
from __future__ import annotations

import argparse
import csv
import io
import json
import math
import os
import sys
from typing import Any, Callable, Dict, List, Mapping, Optional, Sequence

import numpy as np

from . import _core, config
from ._io import check_writable, write_text
from .burst import SHAPES
from .doe import UNITS
from .errors import InputError, SolveError
from .outputs import ALIASES, OUTPUTS, impact_offsets
from .params import DEG, Params
from .simulation import GRAVITY_MODES, simulate
from .validation import integer
from .validation import range_m as check_range
from .validation import threads as check_threads

BURST_OPTIONS = {"rounds": int, "rate_rpm": float, "impulse": float, "duration": float,
                 "shape": str, "barrel_time": float}
SOLVER_OPTIONS = ("t_end", "rtol", "atol", "gravity", "max_steps", "threads")


class UsageError(Exception):
    """A bad command line or scenario: reported on one line, exit code 2."""


class _Parser(argparse.ArgumentParser):
    def error(self, message: str):  # one line, no usage dump, no SystemExit
        raise UsageError(f"{self.prog}: {message}")


# ------------------------------------------------------------------ options


def _names(text: str) -> List[str]:
    return [n.strip() for n in text.split(",") if n.strip()]


def _bound(text: str):
    name, eq, rng = text.partition("=")
    lo, colon, hi = rng.partition(":")
    try:
        if not (eq and colon):
            raise ValueError
        return name.strip(), (float(lo), float(hi))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected NAME=LOW:HIGH, got {text!r}") from None


def _dist(text: str):
    name, eq, spec = text.partition("=")
    if not eq or not spec:
        raise argparse.ArgumentTypeError(f"expected NAME=KIND:key=value,..., got {text!r}")
    return name.strip(), spec.strip()


def _add_common(p: argparse.ArgumentParser) -> None:
    p.add_argument("--config", metavar="FILE.toml", help="scenario file (see shoulderfire.config for the schema)")
    g = p.add_argument_group("shooter and weapon (SI, K2 and C2 per radian unless --per-degree)")
    for name in Params.FIELDS:
        g.add_argument(f"--{name}", type=float, default=None, metavar="X",
                       help=f"{name} ({Params.UNITS[name]}); default {getattr(Params(), name):.6g}")
    g.add_argument("--per-degree", action="store_true",
                   help="read --K2 in N m/deg and --C2 in N m s/deg, as the paper prints them")
    b = p.add_argument_group("burst")
    b.add_argument("--rounds", type=int, help="number of shots (default 3)")
    b.add_argument("--rate-rpm", type=float, help="cyclic rate, rounds/min (default 600)")
    b.add_argument("--impulse", type=float, help="recoil impulse per shot, N s (default 6)")
    b.add_argument("--duration", type=float, help="pulse duration, s (default 3e-3)")
    b.add_argument("--shape", choices=SHAPES[:-1], help="pulse shape (default half-sine; tabulated via --config)")
    b.add_argument("--barrel-time", type=float, help="shot start to muzzle exit, s (default 1e-3)")
    s = p.add_argument_group("solver")
    s.add_argument("--t-end", type=float, help="end of the simulation, s (default 0.3)")
    s.add_argument("--rtol", type=float, help="relative tolerance (default 1e-6)")
    s.add_argument("--atol", type=float, help="absolute tolerance (default 1e-9)")
    s.add_argument("--gravity", choices=GRAVITY_MODES, help="gravity mode (default compensated)")
    s.add_argument("--max-steps", type=int, help="limit on solver steps per trajectory (default 100000)")
    s.add_argument("--threads", type=int, help="worker threads (default: all cores)")
    d = p.add_argument_group("distributed (dask)")
    d.add_argument("--scheduler", metavar="ADDRESS", help="run the analysis on a running Dask scheduler, e.g. tcp://host:8786")
    d.add_argument("--workers", type=int, metavar="N", help="start a local Dask cluster of N worker processes")
    o = p.add_argument_group("output")
    o.add_argument("--json", nargs="?", const="-", metavar="FILE", help="write JSON (to stdout without FILE)")
    o.add_argument("--csv", nargs="?", const="-", metavar="FILE", help="write CSV (to stdout without FILE)")
    o.add_argument("--plot", metavar="FILE.png", help="draw the analysis' figure")


def _range_arg(text: str) -> float:
    """--range through the API's own range check (finite, > 0, <= 1e6 m)."""
    try:
        return check_range(float(text))
    except ValueError as exc:  # float() or InputError
        raise argparse.ArgumentTypeError(str(exc)) from None


def _add_range(p, seed: bool = False):
    p.add_argument("--range", dest="range_m", type=_range_arg, help="target range, m (default 100)")
    if seed:
        p.add_argument("--seed", type=int, help="random seed (default: fresh entropy, printed)")


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="shoulderfire", description="Man-gun model of shoulder-supported automatic fire.")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)

    sim = sub.add_parser("simulate", help="simulate one burst and print a summary table")
    _add_common(sim)
    _add_range(sim)
    sim.set_defaults(func=cmd_simulate)

    sens = sub.add_parser("sensitivity", help="one-at-a-time sensitivity (the paper's Figure 5)")
    _add_common(sens)
    _add_range(sens)
    sens.add_argument("--names", type=_names, help="fields to vary, comma-separated (default K1,K2,C1,C2)")
    sens.add_argument("--span", type=float, help="relative half-width of each sweep (default 0.5)")
    sens.add_argument("--points", type=int, help="points per sweep (default 21)")
    sens.add_argument("--objective", choices=sorted(OUTPUTS), help="output to study (default theta_end)")
    sens.set_defaults(func=cmd_sensitivity)

    mc = sub.add_parser("montecarlo", help="Monte Carlo dispersion over a shooter population")
    _add_common(mc)
    _add_range(mc, seed=True)
    mc.add_argument("--n", type=int, help="number of shooters (default 10000)")
    mc.add_argument("--dist", type=_dist, action="append", metavar="NAME=SPEC",
                    help="e.g. K1=normal:rel_sd=0.1, C2=lognormal:rel_sd=0.2, impulse=uniform:rel=0.05 "
                         "(repeatable; default K1, K2, C1, C2 normal with rel_sd 0.1)")
    mc.add_argument("--chunk", type=int, help="trajectories per batch (default 65536)")
    mc.add_argument("--no-progress", action="store_true", help="no progress bar")
    mc.set_defaults(func=cmd_montecarlo)

    for name, helptext in (("sobol", "Sobol' global sensitivity indices (SALib)"),
                           ("morris", "Morris elementary-effects screening (SALib)")):
        g = sub.add_parser(name, help=helptext)
        _add_common(g)
        _add_range(g, seed=True)
        g.add_argument("--names", type=_names, help="fields to vary (default K1,K2,C1,C2)")
        g.add_argument("--span", type=float, help="uniform ranges base x (1 -+ span) (default 0.5)")
        g.add_argument("--bound", type=_bound, action="append", metavar="NAME=LOW:HIGH", help="absolute range")
        g.add_argument("--objective", choices=sorted(OUTPUTS), help="output to study (default theta_end)")
        if name == "sobol":
            g.add_argument("--n", type=int, help="base sample size, a power of 2 (default 1024)")
            g.add_argument("--second-order", action="store_true", help="also second-order indices")
            g.set_defaults(func=cmd_sobol)
        else:
            g.add_argument("--trajectories", type=int, help="Morris trajectories (default 100)")
            g.add_argument("--levels", type=int, help="grid levels, even (default 4)")
            g.set_defaults(func=cmd_morris)

    fit = sub.add_parser("fit", help="calibrate parameters to measured recoil/velocity/pitch (CSV)")
    _add_common(fit)
    fit.add_argument("data", metavar="DATA.csv", help="header names columns and units, e.g. 't (ms),recoil (mm)'")
    fit.add_argument("--fit", dest="fit_names", type=_names, help="fields to fit (default K1,C1,K2,C2)")
    fit.add_argument("--bound", type=_bound, action="append", metavar="NAME=LOW:HIGH", help="bounds of a fitted field")
    fit.set_defaults(func=cmd_fit)

    opt = sub.add_parser("optimize", help="minimise muzzle climb, spread or recoil over parameters")
    _add_common(opt)
    _add_range(opt, seed=True)
    opt.add_argument("--vary", type=_bound, action="append", metavar="NAME=LOW:HIGH", required=True,
                     help="a design variable and its bounds (repeatable)")
    opt.add_argument("--objective", dest="opt_objective", default="theta_end",
                     choices=sorted([*OUTPUTS, *ALIASES]),
                     help="what to minimise (default theta_end = |pitch at the end of firing|)")
    opt.add_argument("--robust", type=_dist, action="append", metavar="NAME=SPEC",
                     help="a shooter-population distribution: minimise over the population (repeatable)")
    opt.add_argument("--robust-n", type=int, default=128, help="population size per candidate (default 128)")
    opt.add_argument("--robust-stat", default="mean", help="mean or pNN, e.g. p95 (default mean)")
    opt.add_argument("--maxiter", type=int, default=100, help="generations of differential evolution (default 100)")
    opt.set_defaults(func=cmd_optimize)

    pap = sub.add_parser("paper", help="rerun the paper's study and compare with its numbers")
    _add_common(pap)
    pap.add_argument("--outdir", default=".", help="where figure3.png and figure5.png go (default .)")
    pap.add_argument("--no-figures", action="store_true", help="only print the table")
    pap.set_defaults(func=cmd_paper)
    return parser


# ------------------------------------------------------------------ scenario


class Scenario:
    """The defaults, the config file and the command line merged."""

    def __init__(self, args: argparse.Namespace):
        self.args = args
        self.executor = None
        args.scenarios.append(self)  # main() closes what this opens, whatever happens
        self.cfg = config.load(args.config) if args.config else {}
        given = {k: getattr(args, k) for k in Params.FIELDS if getattr(args, k) is not None}
        if args.per_degree:
            given = {k: (v / DEG if k in ("K2", "C2") else v) for k, v in given.items()}
        self.params = config.params_from(self.cfg, given)
        self.burst = config.burst_from(self.cfg, {k: getattr(args, k) for k in BURST_OPTIONS
                                                  if getattr(args, k) is not None})
        solver = dict(self.cfg.get("solver", {}))
        solver.update({k: getattr(args, k) for k in SOLVER_OPTIONS if getattr(args, k) is not None})
        self.threads = check_threads(solver.pop("threads", None))
        self.solve_kw = solver
        if args.scheduler and args.workers:
            raise UsageError("shoulderfire: give --scheduler or --workers, not both")
        if args.workers is not None:
            integer("--workers", args.workers, low=1, high=_core.MAX_THREADS)
        if args.scheduler or args.workers:
            from .parallel import dask_executor

            self.executor = dask_executor(args.scheduler, args.workers)

    def close(self) -> None:
        if self.executor is not None:
            cluster = getattr(self.executor, "_shoulderfire_cluster", None)
            self.executor.close()
            if cluster is not None:
                cluster.close()
            self.executor = None

    def option(self, table: str, name: str, default: Any, attr: Optional[str] = None) -> Any:
        """The command line's value, else the config table's, else the default."""
        value = getattr(self.args, attr or name, None)
        if value is not None:
            return value
        return self.cfg.get(table, {}).get(name, default)


# ------------------------------------------------------------------ output


def _jsonable(obj: Any) -> Any:
    if isinstance(obj, dict):
        return {str(k): _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return _jsonable(obj.tolist())
    if isinstance(obj, (np.floating, float)):
        return None if not math.isfinite(obj) else float(obj)
    if isinstance(obj, np.integer):
        return int(obj)
    return obj


def _emit(args, data: Dict[str, Any], rows: List[Dict[str, Any]], text: Callable[[], str]) -> None:
    """Print the table, and JSON / CSV where asked (stdout or an atomically written file)."""
    to_stdout = "-" in (args.json, args.csv)
    if not to_stdout:
        print(text())
    if args.json:
        payload = json.dumps(_jsonable(data), indent=2)
        print(payload) if args.json == "-" else write_text(args.json, payload + "\n")
    if args.csv:
        buf = io.StringIO()
        writer = csv.DictWriter(buf, fieldnames=list(rows[0]), lineterminator="\n")
        writer.writeheader()
        writer.writerows(_jsonable(rows))
        sys.stdout.write(buf.getvalue()) if args.csv == "-" else write_text(args.csv, buf.getvalue())


def _two_panels(res: Any, left: str, right: str):
    """A figure of two plotting functions (by name) side by side."""
    from . import plotting

    fig, axes = plotting._pyplot().subplots(1, 2, figsize=(11, 4.2), layout="constrained")
    getattr(plotting, left)(res, ax=axes[0])
    getattr(plotting, right)(res, ax=axes[1])
    return fig


def _save_plot(args, draw: Callable[[], Any]) -> None:
    if args.plot:
        from . import plotting

        plotting.save(draw(), args.plot)
        print(f"wrote {args.plot}", file=sys.stderr)


# ------------------------------------------------------------------ commands


def cmd_simulate(args: argparse.Namespace) -> int:
    sc = Scenario(args)
    range_m = check_range(sc.option("sensitivity", "range_m", 100.0))
    res = simulate(sc.params, sc.burst, **sc.solve_kw)
    offsets = res.impact_offsets(range_m)
    shots = [{"shot": k + 1, "muzzle_exit_ms": 1e3 * te, "angle_mrad": 1e3 * a, "offset_m": float(o)}
             for k, (te, a, o) in enumerate(zip(res.burst.muzzle_exit_times, res.shot_angles, offsets))]
    data = {
        "status": res.status.name.lower(), "message": res.message,
        "theta_end_mrad": 1e3 * res.theta_end, "offset_at_range_m": float(impact_offsets(res.theta_end, range_m)),
        "burst_spread_at_range_m": float(offsets.max() - offsets.min()),
        "peak_recoil_mm": 1e3 * res.peak_recoil, "peak_pitch_mrad": 1e3 * res.peak_pitch,
        "range_m": range_m, "shots": shots, "nfev": res.nfev, "nsteps": res.nsteps, "nrejected": res.nrejected,
        "params": sc.params.as_dict(),
    }

    def text() -> str:
        b, r = sc.burst, range_m
        lines = [
            f"shoulderfire simulate: {b.rounds} rounds, {b.shape} {b.impulse:g} N s / {1e3 * b.duration:g} ms "
            f"pulses at {b.rate_rpm:g} rpm; gravity {sc.solve_kw.get('gravity', 'compensated')}; "
            f"t_end {sc.solve_kw.get('t_end', 0.3):g} s", "",
            f"  {'theta_end':<34}{data['theta_end_mrad']:>10.4f} mrad",
            f"  {f'offset at {r:g} m (R tan theta_end)':<34}{data['offset_at_range_m']:>10.4f} m",
            f"  {f'burst vertical spread at {r:g} m':<34}{data['burst_spread_at_range_m']:>10.4f} m",
            f"  {'peak recoil max(X0 - x)':<34}{data['peak_recoil_mm']:>10.3f} mm",
            f"  {'peak pitch max(theta - theta0)':<34}{data['peak_pitch_mrad']:>10.4f} mrad",
            f"  {'solver':<34}{res.nfev:>10d} evaluations, {res.nsteps} steps ({res.nrejected} rejected): "
            f"{data['status']}", "",
            f"  {'shot':>4}  {'muzzle exit (ms)':>16}  {'angle (mrad)':>12}  {f'offset at {r:g} m (m)':>20}",
        ]
        lines += [f"  {s['shot']:>4}  {s['muzzle_exit_ms']:>16.2f}  {s['angle_mrad']:>12.4f}  {s['offset_m']:>20.4f}"
                  for s in shots]
        return "\n".join(lines)

    _emit(args, data, shots, text)
    if not res.success:
        print(f"shoulderfire: solve failed: {res.message}", file=sys.stderr)

    def draw():
        from . import plotting

        t_end = sc.solve_kw.get("t_end", 0.3)
        fine = simulate(sc.params, sc.burst, t_eval=np.linspace(0.0, t_end, 1501), **sc.solve_kw)
        return plotting.plot_trajectory(fine, title="Simulated recoil and pitch (Figure 3)")

    _save_plot(args, draw)
    return 0 if res.success else 1


def _bounds_option(sc: Scenario, table: str):
    bounds = dict(sc.cfg.get(table, {}).get("bounds", {}))
    bounds.update(dict(sc.args.bound or []))
    return bounds or None


def cmd_sensitivity(args: argparse.Namespace) -> int:
    from .sensitivity import oat

    sc = Scenario(args)
    res = oat(sc.params, sc.burst, names=sc.option("sensitivity", "names", ("K1", "K2", "C1", "C2")),
              span=sc.option("sensitivity", "span", 0.5), points=sc.option("sensitivity", "points", 21),
              range_m=sc.option("sensitivity", "range_m", 100.0),
              objective=sc.option("sensitivity", "objective", "theta_end"), threads=sc.threads,
              executor=sc.executor, **sc.solve_kw)
    rows = [{"parameter": n, "factor": f, "value": v, res.objective: y}
            for n in res.names for f, v, y in zip(res.factors[n], res.values[n], res.curves[n])]

    def text() -> str:
        unit = "m at %g m" % res.range_m if res.objective != "peak_recoil" else "m"
        lines = [f"One-at-a-time sensitivity of {res.objective}: each parameter over its sweep, others at base", "",
                 f"  {'rank':>4}  {'param':<12}{'low':>12}{'high':>12}  spread ({unit})"]
        for i, n in enumerate(res.ranking):
            lo, hi = res.values[n][0], res.values[n][-1]
            lines.append(f"  {i + 1:>4}  {n:<12}{lo:>12.5g}{hi:>12.5g}  {res.spread[n]:.4f}")
        if res.n_failed:
            lines.append(f"  warning: {res.n_failed} solves failed; their spreads are NaN")
        return "\n".join(lines)

    _emit(args, res.to_dict(), rows, text)

    _save_plot(args, lambda: _two_panels(res, "plot_oat", "plot_tornado"))
    return 0 if res.n_failed == 0 else 1


def cmd_montecarlo(args: argparse.Namespace) -> int:
    from . import montecarlo

    sc = Scenario(args)
    dists = dict(sc.cfg.get("montecarlo", {}).get("dists", {}))
    dists.update(dict(args.dist or []))
    if not dists:
        dists = {n: {"dist": "normal", "rel_sd": 0.1} for n in ("K1", "K2", "C1", "C2")}
    seed = sc.option("montecarlo", "seed", None)
    keep = sc.option("montecarlo", "keep", "summary")
    res = montecarlo.run(sc.params, sc.burst, dists=dists, n=sc.option("montecarlo", "n", 10_000), seed=seed,
                         range_m=sc.option("montecarlo", "range_m", 100.0),
                         chunk=sc.option("montecarlo", "chunk", 65536), progress=not args.no_progress,
                         keep=keep, threads=sc.threads, executor=sc.executor, **sc.solve_kw)
    s = res.summary
    rows = _flatten(res.to_dict())

    def text() -> str:
        th, imp, bs = s["theta_end"], s["impact"], s["burst_spread"]
        r = imp["range_m"]
        lines = [f"Monte Carlo: {res.n:,} shooters; seed entropy {res.seed_entropy}",
                 "  varied: " + ", ".join(f"{k} ~ {v}" for k, v in res.dists.items()), "",
                 f"  {'theta_end mean +- sd':<34}{1e3 * th['mean']:>10.4f} +- {1e3 * th['sd']:.4f} mrad",
                 f"  {'theta_end P5 / P50 / P95':<34}{1e3 * th['percentiles'][5]:>10.4f} / "
                 f"{1e3 * th['percentiles'][50]:.4f} / {1e3 * th['percentiles'][95]:.4f} mrad",
                 f"  {f'mean point of impact at {r:g} m':<34}{imp['mpi']:>10.4f} m",
                 f"  {'vertical sd of all impacts':<34}{imp['vertical_sd']:>10.4f} m",
                 f"  {'R50 about the MPI':<34}{imp['r50']:>10.4f} m",
                 f"  {'CEP50 about the aim point':<34}{imp['cep50']:>10.4f} m",
                 f"  {'burst spread mean (P95)':<34}{bs['mean']:>10.4f} m ({bs['p95']:.4f} m)",
                 f"  {'peak recoil mean +- sd':<34}{1e3 * s['peak_recoil']['mean']:>10.3f} +- "
                 f"{1e3 * s['peak_recoil']['sd']:.3f} mm",
                 f"  {'solved / failed':<34}{s['n_ok']:>10,} / {res.n - s['n_ok']:,} {s['failures']}"]
        return "\n".join(lines)

    _emit(args, res.to_dict(), rows, text)

    _save_plot(args, lambda: _two_panels(res, "plot_impacts", "plot_theta_histogram"))
    return 0 if s["n_ok"] == res.n else 1


def _flatten(d: Mapping[str, Any], prefix: str = "") -> List[Dict[str, Any]]:
    rows: List[Dict[str, Any]] = []
    for k, v in d.items():
        key = f"{prefix}{k}"
        if isinstance(v, Mapping):
            rows += _flatten(v, key + ".")
        else:
            rows.append({"key": key, "value": v if not isinstance(v, (list, tuple)) else json.dumps(_jsonable(v))})
    return rows


def _global_text(res) -> str:
    cols = list(res.indices)
    lines = [f"{res.method.capitalize()} indices of {res.objective} ({res.n_evaluations:,} model runs)", "",
             f"  {'param':<10}{'low':>11}{'high':>11}" + "".join(f"{c:>14}" for c in cols)]
    for i, n in enumerate(res.names):
        lo, hi = res.bounds[n]
        lines.append(f"  {n:<10}{lo:>11.4g}{hi:>11.4g}" + "".join(f"{res.indices[c][i]:>14.4g}" for c in cols))
    lines.append(f"  ranking: {' > '.join(res.ranking())}")
    return "\n".join(lines)


def _global_rows(res) -> List[Dict[str, Any]]:
    return [{"parameter": n, "low": res.bounds[n][0], "high": res.bounds[n][1],
             **{c: res.indices[c][i] for c in res.indices}} for i, n in enumerate(res.names)]


def _cmd_global(args: argparse.Namespace, table: str, run: Callable[..., Any], **extra: Any) -> int:
    sc = Scenario(args)
    kw = {k: sc.option(table, k, d) for k, d in extra.items()}
    res = run(sc.params, sc.burst, names=sc.option(table, "names", ("K1", "K2", "C1", "C2")),
              span=sc.option(table, "span", 0.5), bounds=_bounds_option(sc, table),
              objective=sc.option(table, "objective", "theta_end"), seed=sc.option(table, "seed", None),
              range_m=sc.option(table, "range_m", 100.0),
              threads=sc.threads, executor=sc.executor, **kw, **sc.solve_kw)
    _emit(args, res.to_dict(), _global_rows(res), lambda: _global_text(res))
    _save_plot(args, lambda: res.plot())
    return 0


def cmd_sobol(args: argparse.Namespace) -> int:
    from .sensitivity import sobol

    args.second_order = args.second_order or None
    return _cmd_global(args, "sobol", sobol, n=1024, second_order=False)


def cmd_morris(args: argparse.Namespace) -> int:
    from .sensitivity import morris

    return _cmd_global(args, "morris", morris, trajectories=100, levels=4)


def cmd_fit(args: argparse.Namespace) -> int:
    from .calibration import calibrate

    sc = Scenario(args)
    res = calibrate(args.data, fit=args.fit_names or ("K1", "C1", "K2", "C2"), params=sc.params, burst=sc.burst,
                    bounds=dict(args.bound or []) or None, threads=sc.threads, **sc.solve_kw)
    rows = [{"parameter": n, "value": res.values[n], "stderr": res.stderr[n], "unit": UNITS[n]} for n in res.names]

    def text() -> str:
        lines = [f"Calibration to {args.data}: {res.message} ({res.nfev} evaluations)", "",
                 f"  {'param':<10}{'value':>14}{'std. error':>14}  unit"]
        lines += [f"  {r['parameter']:<10}{r['value']:>14.6g}{r['stderr']:>14.3g}  {r['unit']}" for r in rows]
        lines.append("  residual RMS: " + ", ".join(f"{c} {v:.4g}" for c, v in res.residual_rms.items()) + " (SI)")
        if not res.identifiable:
            lines.append("  warning: some parameters are not identifiable from these data (std. error inf)")
        return "\n".join(lines)

    _emit(args, res.to_dict(), rows, text)
    _save_plot(args, lambda: res.plot())
    return 0 if res.success else 1


def cmd_optimize(args: argparse.Namespace) -> int:
    from .optimization import optimize

    sc = Scenario(args)
    robust = None
    if args.robust:
        robust = {"dists": dict(args.robust), "n": args.robust_n, "stat": args.robust_stat,
                  "seed": 0 if args.seed is None else args.seed}
    res = optimize(args.opt_objective, vary=dict(args.vary), params=sc.params, burst=sc.burst, robust=robust,
                   range_m=args.range_m or 100.0, seed=args.seed, maxiter=args.maxiter, threads=sc.threads,
                   **sc.solve_kw)
    rows = [{"parameter": n, "value": v, "unit": UNITS[n]} for n, v in res.values.items()]

    def text() -> str:
        how = f" (robust: {args.robust_stat} over the population)" if robust else ""
        lines = [f"Minimised {res.objective}{how}: "
                 f"{res.fun:.6g} {res.unit} after {res.nit} generations, {res.n_evaluations:,} solves", ""]
        lines += [f"  {r['parameter']:<10}{r['value']:>14.6g}  {r['unit']}" for r in rows]
        lines.append(f"  {res.message}")
        return "\n".join(lines)

    _emit(args, res.to_dict(), rows, text)
    _save_plot(args, lambda: res.plot())
    return 0


def cmd_paper(args: argparse.Namespace) -> int:
    from .paper import reproduce

    sc = Scenario(args)
    cmp = reproduce(None if args.no_figures else args.outdir, sc.params, sc.burst, threads=sc.threads,
                    **sc.solve_kw)
    data = {"range_m": cmp.oat.range_m, "ours": cmp.oat.spread, "paper": cmp.paper_spread,
            "ranking_ours": cmp.oat.ranking, "ranking_paper": cmp.paper_ranking, "figures": cmp.figures}
    rows = [{"parameter": n, "ours_m": cmp.oat.spread[n], "paper_m": cmp.paper_spread[n]} for n in cmp.oat.names]
    _emit(args, data, rows, cmp.table)
    for path in cmp.figures.values():
        print(f"wrote {path}", file=sys.stderr)
    return 0


def check_outputs(args: argparse.Namespace) -> None:
    """Every output path is checked before any work, by one rule (see ``_io``)."""
    for option, path in (("--json", args.json), ("--csv", args.csv), ("--plot", getattr(args, "plot", None))):
        if path and path != "-":
            check_writable(path, option)
    if getattr(args, "plot", None):
        from .plotting import check_format

        check_format(args.plot)
    outdir = getattr(args, "outdir", None)
    if outdir and not getattr(args, "no_figures", False):
        if os.path.exists(outdir) and not os.path.isdir(outdir):
            raise InputError(f"--outdir {outdir!r} exists and is not a directory")
        os.makedirs(outdir, exist_ok=True)
        check_writable(os.path.join(outdir, "figure3.png"), "--outdir")


def main(argv: Optional[Sequence[str]] = None) -> int:
    """Run the command line; returns the exit code (0 ok, 1 a solve failed, 2 usage error)."""
    parser = build_parser()
    try:
        args = parser.parse_args(list(sys.argv[1:] if argv is None else argv))
        if args.command is None:
            parser.print_help()
            return 2
        args.scenarios = []
        check_outputs(args)
        try:
            return int(args.func(args))
        finally:
            for sc in args.scenarios:
                sc.close()
    except KeyboardInterrupt:
        print("shoulderfire: interrupted", file=sys.stderr)
        return 130
    except UsageError as exc:
        print(f"{exc}", file=sys.stderr)
        return 2
    except SolveError as exc:
        print(f"shoulderfire: solve failed: {exc}", file=sys.stderr)
        return 1
    except MemoryError as exc:  # InputTooLargeError, or numpy's own
        print(f"shoulderfire: error: out of memory: {exc or 'the request is too large'}", file=sys.stderr)
        return 2
    except (InputError, TypeError, OSError, ImportError) as exc:
        print(f"shoulderfire: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
