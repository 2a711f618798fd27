"""The command line: ``shoulderfire simulate`` (and the analyses, see ``--help``).

``main(argv) -> int`` never raises for a user error: it prints one line and
returns 2.
"""
from __future__ import annotations

import argparse
import json
import math
import os
import sys
import tempfile
from typing import Any, Dict, List, Optional, Sequence

import numpy as np

from . import _core
from .burst import SHAPES, Burst
from .engine import GRAVITY_MODES, simulate
from .params import DEG, Params


class UsageError(Exception):
    """A bad command line or scenario: reported on one line, exit code 2."""


class _Parser(argparse.ArgumentParser):
    def error(self, message: str):  # one line, no usage dump, no SystemExit traceback
        raise UsageError(f"{self.prog}: {message}")


def _add_model_options(p: argparse.ArgumentParser) -> None:
    g = p.add_argument_group("shooter and weapon (SI, K2 and C2 per radian unless --per-degree)")
    for name in Params.FIELDS:
        g.add_argument(f"--{name}", type=float, default=None, metavar="X",
                       help=f"{name} ({Params.UNITS[name]}); default {getattr(Params(), name):.6g}")
    g.add_argument("--per-degree", action="store_true",
                   help="read --K2 in N m/deg and --C2 in N m s/deg, as the paper prints them")
    b = p.add_argument_group("burst")
    b.add_argument("--rounds", type=int, default=None, help="number of shots (default 3)")
    b.add_argument("--rate-rpm", type=float, default=None, help="cyclic rate, rounds/min (default 600)")
    b.add_argument("--impulse", type=float, default=None, help="recoil impulse per shot, N s (default 6)")
    b.add_argument("--duration", type=float, default=None, help="pulse duration, s (default 3e-3)")
    b.add_argument("--shape", choices=SHAPES[:-1], default=None, help="pulse shape (default half-sine)")
    b.add_argument("--barrel-time", type=float, default=None, help="shot start to muzzle exit, s (default 1e-3)")
    s = p.add_argument_group("solver")
    s.add_argument("--t-end", type=float, default=0.3, help="end of the simulation, s (default 0.3)")
    s.add_argument("--rtol", type=float, default=1e-6, help="relative tolerance (default 1e-6)")
    s.add_argument("--atol", type=float, default=1e-9, help="absolute tolerance (default 1e-9)")
    s.add_argument("--max-steps", type=int, default=100_000, help="limit on solver steps (default 100000)")
    s.add_argument("--gravity", choices=GRAVITY_MODES, default="compensated", help="gravity mode")
    s.add_argument("--range", dest="range_m", type=float, default=100.0, help="target range, m (default 100)")


def params_from_args(args: argparse.Namespace) -> Params:
    given = {k: getattr(args, k) for k in Params.FIELDS if getattr(args, k) is not None}
    if args.per_degree:
        return Params.from_paper(**given)
    return Params(**given)


def burst_from_args(args: argparse.Namespace) -> Burst:
    keys = {"rounds": "rounds", "rate_rpm": "rate_rpm", "impulse": "impulse", "duration": "duration",
            "shape": "shape", "barrel_time": "barrel_time"}
    return Burst(**{k: getattr(args, a) for k, a in keys.items() if getattr(args, a) is not None})


def solve_kw(args: argparse.Namespace) -> Dict[str, Any]:
    return dict(t_end=args.t_end, rtol=args.rtol, atol=args.atol, gravity=args.gravity,
                max_steps=args.max_steps)


def write_atomic(path: str, text: str) -> None:
    """Write to a temporary file beside ``path`` and rename it into place."""
    directory = os.path.dirname(os.path.abspath(path))
    fd, tmp = tempfile.mkstemp(prefix=".shoulderfire-", dir=directory)
    try:
        with os.fdopen(fd, "w") as fh:
            fh.write(text)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def _simulate_summary(res, range_m: float) -> Dict[str, Any]:
    offsets = res.impact_offsets(range_m)
    return {
        "status": res.status.name.lower(),
        "message": res.message,
        "theta_end_mrad": 1e3 * res.theta_end,
        "offset_at_range_m": range_m * math.tan(res.theta_end),
        "burst_spread_at_range_m": float(offsets.max() - offsets.min()),
        "peak_recoil_mm": 1e3 * res.peak_recoil,
        "peak_pitch_mrad": 1e3 * res.peak_pitch,
        "range_m": range_m,
        "shots": [
            {"shot": k + 1, "muzzle_exit_ms": 1e3 * te, "angle_mrad": 1e3 * a, "offset_m": float(o)}
            for k, (te, a, o) in enumerate(zip(res.burst.muzzle_exit_times, res.shot_angles, offsets))
        ],
        "nfev": res.nfev, "nsteps": res.nsteps, "nrejected": res.nrejected,
    }


def _format_simulate(summary: Dict[str, Any], burst: Burst, gravity: str, t_end: float) -> str:
    r = summary["range_m"]
    lines = [
        f"shoulderfire simulate: {burst.rounds} rounds, {burst.shape} {burst.impulse:g} N s / "
        f"{1e3 * burst.duration:g} ms pulses at {burst.rate_rpm:g} rpm; gravity {gravity}; t_end {t_end:g} s",
        "",
        f"  {'theta_end':<34}{summary['theta_end_mrad']:>10.4f} mrad",
        f"  {f'offset at {r:g} m (R tan theta_end)':<34}{summary['offset_at_range_m']:>10.4f} m",
        f"  {f'burst vertical spread at {r:g} m':<34}{summary['burst_spread_at_range_m']:>10.4f} m",
        f"  {'peak recoil max(X0 - x)':<34}{summary['peak_recoil_mm']:>10.3f} mm",
        f"  {'peak pitch max(theta - theta0)':<34}{summary['peak_pitch_mrad']:>10.4f} mrad",
        f"  {'solver':<34}{summary['nfev']:>10d} evaluations, {summary['nsteps']} steps "
        f"({summary['nrejected']} rejected): {summary['status']}",
        "",
        f"  {'shot':>4}  {'muzzle exit (ms)':>16}  {'angle (mrad)':>12}  {f'offset at {r:g} m (m)':>20}",
    ]
    for s in summary["shots"]:
        lines.append(f"  {s['shot']:>4}  {s['muzzle_exit_ms']:>16.2f}  {s['angle_mrad']:>12.4f}  {s['offset_m']:>20.4f}")
    return "\n".join(lines)


def cmd_simulate(args: argparse.Namespace) -> int:
    params, burst = params_from_args(args), burst_from_args(args)
    kw = solve_kw(args)
    res = simulate(params, burst, **kw)
    summary = _simulate_summary(res, args.range_m)
    if args.json:
        print(json.dumps(summary, indent=2))
    else:
        print(_format_simulate(summary, burst, args.gravity, args.t_end))
    if not res.success:
        print(f"shoulderfire: solve failed: {res.message}", file=sys.stderr)
    if args.plot:
        from . import plotting

        fine = simulate(params, burst, t_eval=np.linspace(0.0, args.t_end, 1501), **kw)
        axes = plotting.plot_trajectory(fine, title="Simulated recoil and pitch (Figure 3)")
        plotting.save(axes, args.plot)
        print(f"wrote {args.plot}")
    return 0 if res.success else 1


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="shoulderfire", description="Man-gun model of shoulder-supported automatic fire.")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    sim = sub.add_parser("simulate", help="simulate one burst and print a summary table")
    _add_model_options(sim)
    sim.add_argument("--json", action="store_true", help="print the summary as JSON")
    sim.add_argument("--plot", metavar="FILE.png", help="draw recoil, velocity and pitch against time")
    sim.set_defaults(func=cmd_simulate)
    return parser


def main(argv: Optional[Sequence[str]] = None) -> int:
    """Run the command line; returns the exit code (0 ok, 1 solve failed, 2 usage error)."""
    parser = build_parser()
    try:
        args = parser.parse_args(list(sys.argv[1:] if argv is None else argv))
        if args.command is None:
            parser.print_help()
            return 2
        return int(args.func(args))
    except UsageError as exc:
        print(f"{exc}", file=sys.stderr)
        return 2
    except (_core.InputError, TypeError, OSError) as exc:
        print(f"shoulderfire: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
