"""The command line::

    shoulderfire simulate | sensitivity | montecarlo | sobol | morris | fit | optimize | paper

``main(argv) -> int`` never raises for a user error: it prints one line on
stderr and returns 2. Values come from the defaults, then ``--config FILE.toml``,
then the options given.
"""
from __future__ import annotations

import argparse
import contextlib
import csv
import io
import json
import os
import signal
import sys
from typing import Any, Callable, Dict, List, Mapping, Optional, Sequence

import numpy as np

from .. import _core
from ..inputs.control import CONTROLS
from ..inputs.params import Params, SpatialParams
from ..solve.simulation import simulate
from ..util._io import check_outputs as check_io
from ..util._io import write_text
from ..util.errors import InputError, SolveError
from ..util.validation import integer
from ..util.validation import range_m as check_range
from . import config, options
from .records import compare_result, csv_record_line, jsonable, provenance
from .scenario import Scenario, UsageError, field_flag, resolve
from .termination import Terminated, catch_termination

# ------------------------------------------------------------------ parser


class _Parser(argparse.ArgumentParser):
    def __init__(self, *args: Any, **kw: Any):
        # No abbreviations: `--round 5` taken as `--rounds` hides a typo (and breaks when an option is added).
        kw.setdefault("allow_abbrev", False)
        super().__init__(*args, **kw)

    def error(self, message: str):  # one line, no usage dump, no SystemExit
        raise UsageError(f"{self.prog}: {_suggest(self, message)}")

    def parse_args(self, args=None, namespace=None):
        ns, extras = self.parse_known_args(args, namespace)
        if extras:  # name the command, and the option closest to a mistyped one
            sub = getattr(self, "commands", {}).get(getattr(ns, "command", None), self)
            sub.error(f"unrecognized arguments: {' '.join(extras)}")
        return ns


def _suggest(parser: argparse.ArgumentParser, message: str) -> str:
    """argparse's message, with the closest valid option or command to a mistyped one."""
    import difflib
    import re

    m = re.match(r"unrecognized arguments: (\S+)", message)
    if m and m.group(1).startswith("-"):
        word = m.group(1).split("=")[0]
        valid = [o for o in parser._option_string_actions if o.startswith("--")]
        close = difflib.get_close_matches(word, valid, n=1, cutoff=0.6)
        return f"unrecognized option {word}" + (f"; did you mean {close[0]}?" if close else "") + \
            " (--help lists the options)"
    m = re.match(r"argument COMMAND: invalid choice: '([^']*)'", message)
    if m:
        close = difflib.get_close_matches(m.group(1), list(options.COMMANDS), n=1)
        return f"unknown command {m.group(1)!r}" + (f"; did you mean {close[0]!r}?" if close else "") + \
            f" (commands: {', '.join(options.COMMANDS)})"
    return message


def _add_common(p: argparse.ArgumentParser, command: str) -> None:
    features = options.FEATURES[command]
    if "server" in features:  # a command that serves: its own options only
        return
    if "bare" in features:  # a command that solves nothing: only the output options
        if "replay" in features:
            p.add_argument("--config", metavar="FILE", help=f"a scenario file whose [{command}] table gives the "
                           "inputs, or this command's result (--json) or file (--out) to repeat its run")
        o = p.add_argument_group("output")
        o.add_argument("--json", nargs="?", const="-", metavar="FILE", help="write JSON (to stdout without FILE)")
        o.add_argument("--csv", nargs="?", const="-", metavar="FILE", help="write CSV (to stdout without FILE)")
        return
    p.add_argument("--config", metavar="FILE", help="a scenario file (TOML: every table and key in docs/scenario.md), "
                   "or a result file (.json, .csv, .parquet) to repeat its run")
    g = p.add_argument_group("shooter and weapon (SI, K2 and C2 per radian unless --per-degree)")
    fields = SpatialParams.FIELDS if "model" in features else Params.FIELDS
    if "model" in features:
        g.add_argument("--model", choices=options.MODEL_NAMES, default=None,
                       help="the planar model of the paper, or the spatial one with torso yaw (default planar, "
                            "or the scenario file's params.model)")
    defaults = SpatialParams()
    for name in fields:
        spatial = ", spatial model" if name in SpatialParams.YAW_FIELDS else ""
        g.add_argument(field_flag(name), dest=name, type=float, default=None, metavar="X",
                       help=f"{SpatialParams.DESCRIPTIONS[name]} ({SpatialParams.UNITS[name]}{spatial}); "
                            f"default {getattr(defaults, name):.6g}")
        if field_flag(name) != f"--{name}":  # the field's own spelling, accepted quietly
            g.add_argument(f"--{name}", dest=name, type=float, default=None, help=argparse.SUPPRESS)
    g.add_argument("--per-degree", action="store_true",
                   help="read --K2 in N m/deg and --C2 in N m s/deg, as the paper prints them")
    g.add_argument("--control", choices=tuple(CONTROLS), default=None,
                   help="the shooter's delayed aim control: a preset from the human-operator crossover model, its "
                        "gains derived for this shooter (docs/model.md); --tau-c, --Kp-theta, ... override it "
                        "(default passive)")
    solver = options.solver_options(command) + ((options.THREADS,) if "threads" in features else ())
    tables = [("burst", options.BURST),
              ("ammunition (shots from a cartridge or a pressure curve)", options.AMMUNITION),
              ("solver", solver)]
    if "target" in features:
        tables.append(("target (hit probabilities; any of these sets one)", options.TARGET))
    if "range" in features:
        tables.append(("the bullet's flight (hits at range; needs the ballistics extra)", options.FLIGHT))
        tables.append(("error budget at range (hits at range)", options.BUDGET))
    for title, table in tables:
        group = p.add_argument_group(title)
        for opt in table:
            opt.add_to(group)
    if "distributed" in features:
        d = p.add_argument_group("distributed (dask)")
        d.add_argument("--scheduler", metavar="ADDRESS",
                       help="run the analysis on a running Dask scheduler, e.g. tcp://host:8786")
        d.add_argument("--workers", type=int, metavar="N", help="start a local Dask cluster of N worker processes")
    o = p.add_argument_group("output")
    o.add_argument("--json", nargs="?", const="-", metavar="FILE", help="write JSON (to stdout without FILE)")
    o.add_argument("--csv", nargs="?", const="-", metavar="FILE", help="write CSV (to stdout without FILE)")
    o.add_argument("--plot", metavar="FILE.png", help="draw the analysis' figure")
    o.add_argument("--quiet", "-q", action="store_true", help="no progress bar")


def build_parser() -> argparse.ArgumentParser:
    """The parser, built from :data:`shoulderfire.command.options.COMMANDS` (one table for the
    options and the scenario file's keys)."""
    parser = _Parser(prog="shoulderfire", description="Man-gun model of shoulder-supported automatic fire.")
    parser.add_argument("--version", action="version", version=f"shoulderfire {_core.__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    parser.commands = {}  # type: ignore[attr-defined]
    for command, (helptext, opts) in options.COMMANDS.items():
        p = sub.add_parser(command, help=helptext, description=helptext,
                           aliases=options.COMMAND_ALIASES.get(command, ()))
        _add_common(p, command)
        for opt in opts:
            opt.add_to(p)
        # An alias runs the command under its own name (argparse would record the alias).
        p.set_defaults(func=COMMAND_FUNCTIONS[command], command=command)
        parser.commands[command] = p  # type: ignore[attr-defined]
    return parser


# ------------------------------------------------------------------ output


def _emit(args, data: Dict[str, Any], rows: List[Dict[str, Any]], text: Callable[[], str]) -> None:
    """Print the table, and JSON / CSV where asked (stdout or an atomically written file).
    The JSON records the run: the version, the command and every input (``inputs``, the
    scenario-file tables), so that ``--config RESULT.json`` repeats it."""
    to_stdout = "-" in (args.json, args.csv)
    if not to_stdout:
        print(text())
    if args.json is not None:
        record = {**provenance(args), **data}
        payload = json.dumps(jsonable(record), indent=2)
        print(payload) if args.json == "-" else write_text(args.json, payload + "\n")
    if args.csv is not None:
        buf = io.StringIO()
        if args.csv != "-":  # a file carries what made it: `--config FILE.csv` replays it
            buf.write(csv_record_line(args))
        writer = csv.DictWriter(buf, fieldnames=list(rows[0]), lineterminator="\n")
        writer.writeheader()
        writer.writerows(jsonable(rows))
        sys.stdout.write(buf.getvalue()) if args.csv == "-" else write_text(args.csv, buf.getvalue())


def _two_panels(res: Any, left: str, right: str):
    """A figure of two plotting functions (by name) side by side."""
    from ..plots import plotting

    fig, axes = plotting._pyplot().subplots(1, 2, figsize=(11, 4.2), layout="constrained")
    getattr(plotting, left)(res, ax=axes[0])
    getattr(plotting, right)(res, ax=axes[1])
    return fig


def _save_plot(args, draw: Callable[[], Any]) -> None:
    if args.plot:
        from ..plots import plotting

        plotting.save(draw(), args.plot)
        print(f"wrote {args.plot}", file=sys.stderr)


# ------------------------------------------------------------------ commands


def cmd_simulate(args: argparse.Namespace) -> int:
    sc = resolve(args)
    range_m = check_range(sc["range_m"])
    aim = sc["aim_sd_mrad"]
    if aim and sc.target is None:
        raise UsageError("shoulderfire simulate: --aim-sd (simulate.aim_sd_mrad) acts on the hit probabilities: "
                         "give a target too (--target, --width/--height or a [target] table)")
    res = simulate(sc.params, sc.burst, **sc.solve_kw)
    data = res.to_dict(range_m, sc.target, aim)
    _emit(args, data, data["shots"], lambda: res.report(range_m, sc.target, aim))
    if not res.success:
        print(f"shoulderfire: solve failed: {res.message}", file=sys.stderr)

    def dense(points: int):
        """The same solve, sampled at ``points`` times over [0, t_end] (dense output)."""
        kw = {k: v for k, v in sc.solve_kw.items() if k != "t_end"}
        return simulate(sc.params, sc.burst, t_end=res.t_end, t_eval=np.linspace(0.0, res.t_end, points), **kw)

    def draw():
        from ..plots import plotting

        fine = dense(1501)
        what = "recoil, pitch, shoulder force and yaw" if sc.model == "spatial" else \
            "recoil and pitch (Figure 3) and the shoulder force"
        return plotting.plot_trajectory(fine, title=f"Simulated {what}")

    _save_plot(args, draw)
    if args.history is not None:
        from ..analyses.export import history_columns, write_csv_columns

        points = integer("--history-points", sc["history_points"], low=2, high=10**7)
        write_csv_columns(args.history, history_columns(dense(points)))
        if args.history != "-":
            print(f"wrote {args.history}", file=sys.stderr)
    if args.track:
        from ..plots import plotting

        plotting.save(res.plot_track(range_m, target=sc.target), args.track)
        print(f"wrote {args.track}", file=sys.stderr)
    return 0 if res.success else 1


def cmd_sensitivity(args: argparse.Namespace) -> int:
    from ..analyses.sensitivity import oat

    sc = resolve(args)
    res = oat(sc.params, sc.burst, names=sc["names"], span=sc["span"], points=sc["points"],
              range_m=sc.range_for(sc["objective"], spread_of_angles=True), objective=sc["objective"],
              threads=sc.threads, executor=args.resources.enter_context(sc.executor()),
              target=sc.target, progress=sc.progress, **sc.solve_kw)
    _emit(args, res.to_dict(), res.rows(), res.report)

    _save_plot(args, lambda: _two_panels(res, "plot_oat", "plot_tornado"))
    return 0 if res.n_failed == 0 else 1


def _drawn(sc: Scenario) -> Any:
    """The population a command draws from: --population's file, else the --dist table
    (None when neither is given)."""
    path = sc["population"]
    marginals = sc["dists"] if any(o.key == "dists" for o in options.COMMANDS[sc.command][1]) else None
    if path and marginals:
        raise UsageError(f"shoulderfire {sc.command}: give --population (a joint population) or --dist (independent "
                         "marginals), not both")
    if path:
        from ..inputs.population import from_record, load

        return from_record(path) if isinstance(path, Mapping) else load(path)  # a file, or a result's record of one
    return marginals or None


def cmd_montecarlo(args: argparse.Namespace) -> int:
    from ..analyses import montecarlo

    sc = resolve(args)
    dists = _drawn(sc) or {n: {"dist": "normal", "rel_sd": 0.1} for n in ("K1", "K2", "C1", "C2")}
    res = montecarlo.run(sc.params, sc.burst, dists=dists, n=sc["n"], seed=sc["seed"], range_m=sc["range_m"],
                         chunk=sc["chunk"], progress=sc.progress, keep=sc["keep"], threads=sc.threads,
                         parquet=args.parquet, record=sc.inputs() if args.parquet else None,
                         executor=args.resources.enter_context(sc.executor()), target=sc.target,
                         outputs=sc["outputs"], **sc.solve_kw)
    s = res.summary
    _emit(args, res.to_dict(), _flatten(res.to_dict()), res.report)

    impacts = "plot_pattern" if sc.model == "spatial" else "plot_impacts"
    _save_plot(args, lambda: _two_panels(res, impacts, "plot_theta_histogram"))
    return 0 if s["n_ok"] == res.n else 1


def _flatten(d: Mapping[str, Any], prefix: str = "") -> List[Dict[str, Any]]:
    rows: List[Dict[str, Any]] = []
    for k, v in d.items():
        key = f"{prefix}{k}"
        if isinstance(v, Mapping):
            rows += _flatten(v, key + ".")
        else:
            rows.append({"key": key, "value": v if not isinstance(v, (list, tuple)) else json.dumps(jsonable(v))})
    return rows


def _cmd_global(args: argparse.Namespace, run: Callable[..., Any], *own: str) -> int:
    sc = resolve(args)
    pop = _drawn(sc)
    if pop is not None and (sc["bounds"] or args.names is not None):
        raise UsageError(f"shoulderfire {sc.command}: --population gives the varied fields and their distributions; "
                         "drop --names and --bound")
    res = run(sc.params, sc.burst, names=sc["names"], span=sc["span"], bounds=sc["bounds"] or None,
              objective=sc["objective"], seed=sc["seed"], range_m=sc.range_for(sc["objective"]),
              threads=sc.threads, executor=args.resources.enter_context(sc.executor()), target=sc.target,
              progress=sc.progress, dists=pop,
              **{k: sc[k] for k in own}, **sc.solve_kw)
    _emit(args, res.to_dict(), res.rows(), res.report)
    _save_plot(args, lambda: res.plot())
    return 0


def cmd_sobol(args: argparse.Namespace) -> int:
    from ..analyses.sensitivity import sobol

    return _cmd_global(args, sobol, "n", "second_order")


def cmd_morris(args: argparse.Namespace) -> int:
    from ..analyses.sensitivity import morris

    return _cmd_global(args, morris, "trajectories", "levels")


def _has_yaw(path: Any) -> bool:
    """Whether a CSV file's header names a yaw column (the spatial model then fits it)."""
    import re

    try:
        with open(path, encoding="utf-8-sig") as fh:
            return re.search(r"(^|,)\s*yaw\b", fh.readline()) is not None
    except (OSError, UnicodeDecodeError, TypeError):
        return False  # the fit reports what is wrong with the file


def cmd_calibrate(args: argparse.Namespace) -> int:
    from ..analyses.calibration import calibrate, compare_models, noise_si, passive_of
    from ..analyses.fit_problem import FIT_SOLVER

    sc = resolve(args)
    data = sc["data"]
    data = [data] if isinstance(data, str) else list(data or [])
    if not data:
        raise UsageError("shoulderfire calibrate: give the measured data, DATA.csv (or `data` in the [calibrate] "
                         "table)")
    if sc.model_given is None and any(_has_yaw(f) for f in data):  # a yaw channel: the spatial model, before
        args.model = "spatial"  # the control preset derives its gains (the yaw gains included)
        args.scenarios.pop()
        sc = resolve(args)
    noise = noise_si(sc["noise"]) if sc["noise"] else None
    for key, value in FIT_SOLVER.items():  # the fit's own tolerances, recorded so that its result replays it
        sc.solve_kw.setdefault(key, value)
    profile = None if sc["profile"] is None else [n for n in sc["profile"] if n != "none"]
    kw = dict(params=sc.params, burst=sc.burst, bounds=sc["bounds"] or None, noise=noise, t0=sc["t0"],
              threads=sc.threads, progress=sc.progress, model=sc.model_given or sc.model, units=sc["units"] or None,
              **sc.solve_kw)
    passive_fit, passive_params = passive_of(sc["fit"], sc.params)
    if sc["compare"] and passive_fit == tuple(sc["fit"]) and passive_params == sc.params:
        raise UsageError("shoulderfire calibrate: --compare fits the passive shooter beside this one, and this one "
                         "is passive: give --control trained|novice (and fit its gains, e.g. --fit "
                         "K1,C1,K2,C2,Kp_theta,Kd_theta)")
    res = calibrate(data if len(data) > 1 else data[0], fit=sc["fit"], profile=profile, **kw)
    sc.solve_kw["t_end"] = res.t_end  # the result records the model time the fit solved to
    source = data[0] if len(data) == 1 else f"{len(data)} records"
    record, text = res.to_dict(), lambda: res.report(source)
    if sc["compare"]:
        other = calibrate(data if len(data) > 1 else data[0], fit=passive_fit, **{**kw, "params": passive_params})
        cmp = compare_models({"passive": other, "with control": res})
        record["comparison"] = cmp.to_dict()
        text = lambda: res.report(source) + "\n\n" + cmp.report()
    _emit(args, record, res.rows(), text)
    _save_plot(args, lambda: res.plot())
    return 0 if res.success and res.plausible else 1


def cmd_population(args: argparse.Namespace) -> int:
    from ..analyses.population_fit import population_from_estimates
    from .records import file_digest, fit_estimates, population_config

    # The command line's own options first, then the --config file's, then the defaults.
    recorded = population_config(args.config) if args.config else {}

    def given(key: str, default: Any) -> Any:
        value = getattr(args, key)
        return value if value not in (None, []) else recorded.get(key, default)

    fits = list(given("fits", []))
    if len(fits) < 2:
        raise UsageError("shoulderfire population: give two or more fits (calibrate --json result files), one per "
                         "shooter")
    names = given("names", None)
    accept = [n for part in (args.accept_flagged or []) for n in part] or list(recorded.get("accept_flagged", []))
    method, bootstrap, seed = given("method", "bootstrap"), given("bootstrap", 200), given("seed", 0)
    names, est, covs, admitted = fit_estimates(fits, list(names) if names else None, accept)
    inputs = {"fits": fits, "names": list(names), "bootstrap": bootstrap, "method": method, "seed": seed,
              "accept_flagged": accept}
    pop = population_from_estimates(names, est, covs, bootstrap=bootstrap, seed=seed, method=method,
                                    provenance={"fits": [file_digest(p) for p in fits], "admitted_flagged": admitted,
                                                "inputs": inputs})
    if args.out:
        pop.save(args.out)
    corr = pop.corr
    kind = "posterior draws (emcee)" if method == "bayes" else "bootstrap replicates"
    lines = [f"Population of {len(fits)} fitted shooters (two-stage: each fit's own noise removed; "
             f"{len(pop.replicates)} {kind})", "", "  " + pop.describe(), "", "  correlations:"]
    lines += ["  " + f"{n:<10}" + "".join(f"{corr[i, j]:>8.2f}" for j in range(len(names)))
              for i, n in enumerate(names)]
    for path, flags in admitted.items():
        lines.append(f"  admitted by --accept-flagged: {path} ({'; '.join(flags)})")
    if args.out:
        lines.append(f"  wrote {args.out} (montecarlo --population {args.out})")
    rows = [{"field": n, "log": pop.log[i], "mean": float(pop.mean[i]), "sd": float(np.sqrt(pop.cov[i, i]))}
            for i, n in enumerate(names)]
    _emit(args, {"population": pop.as_spec()}, rows, lambda: "\n".join(lines))
    return 0


def cmd_optimize(args: argparse.Namespace) -> int:
    from ..analyses.optimization import optimize

    sc = resolve(args)
    if not sc["vary"]:
        raise UsageError("shoulderfire optimize: give at least one --vary NAME=LOW:HIGH (or an [optimize.vary] table)")
    robust = None
    if sc["robust"]:
        robust = {"dists": sc["robust"], "n": sc["robust_n"], "stat": sc["robust_stat"],
                  "seed": 0 if sc["seed"] is None else sc["seed"]}
    res = optimize(sc["objective"], vary=sc["vary"], params=sc.params, burst=sc.burst, robust=robust,
                   range_m=sc.range_for(sc["objective"]), seed=sc["seed"], maxiter=sc["maxiter"],
                   threads=sc.threads, target=sc.target, progress=sc.progress, **sc.solve_kw)
    _emit(args, res.to_dict(), res.rows(), res.report)
    _save_plot(args, lambda: res.plot())
    return 0


def cmd_compare(args: argparse.Namespace) -> int:
    from ..analyses.compare import Case, compare

    files = list(args.scenarios_files)
    if args.config and files:
        raise UsageError("shoulderfire compare: give the scenario files, or --config with a compare result file "
                         "(--json) to replay it, not both")
    if args.config:  # a comparison's result file: its cases, their names and its own options replayed
        names, case_tables = compare_result(args.config)
    else:
        if len(files) < 2:
            raise UsageError("shoulderfire compare: give two or more scenario files (or result files); the first "
                             "is the baseline")
        stems = [os.path.splitext(os.path.basename(f))[0] for f in files]
        names = [s if stems.count(s) == 1 else f"{s} ({i + 1})" for i, s in enumerate(stems)]
        case_tables = []
        for path in files:
            case_tables.append(config.load(path, args.command))  # a fit result: its fitted shooter
    cases: List[Any] = []
    scenarios: List[Scenario] = []
    for i, (name, tables) in enumerate(zip(names, case_tables)):
        source = files[i] if files else f"{args.config}, case {name!r}"
        if i > 0 and "compare" in tables and tables["compare"] != case_tables[0].get("compare"):
            raise UsageError(f"shoulderfire compare: {source}: a [compare] table in a case after the first would be "
                             "ignored: the comparison's own options (n, seed, outputs, ...) come from the first file "
                             "and the command line")
        case_args = argparse.Namespace(**vars(args))
        case_args.config, case_args.config_tables = source, tables
        try:
            sc = resolve(case_args)
        except InputError as exc:  # which of the files holds the bad value
            raise UsageError(f"shoulderfire compare: {source}: {exc}") from None
        if scenarios:
            sc._seed = scenarios[0]["seed"]  # one seed, drawn once, recorded alike in every case
        scenarios.append(sc)
        cases.append(Case(name, sc.params, sc.burst, sc.target, dict(sc.solve_kw)))
    args.case_names = names
    first = scenarios[0]
    res = compare(cases, outputs=first["outputs"], n=first["n"], dists=_drawn(first),
                  seed=first["seed"] if first["n"] > 1 else 0, range_m=first["range_m"],
                  confidence=first["confidence"], threads=first.threads)
    _emit(args, res.to_dict(), res.rows(), res.report)
    _save_plot(args, lambda: res.plot())
    return 0 if not res.n_failed.any() else 1


def cmd_outputs(args: argparse.Namespace) -> int:
    from ..metrics.outputs import OUTPUTS, SYNONYMS

    rows = [{"name": o.name, "unit": o.unit, "display": o.display_unit, "meaning": o.label,
             "needs": ", ".join(w for w, f in (("spatial model", o.spatial), ("target", o.needs_target),
                                                ("range", o.at_target)) if f)} for o in OUTPUTS.values()]
    width = max(len(r["name"]) for r in rows)
    lines = [f"  {'output':<{width}}  {'unit':<6}  meaning (needs)", ""]
    lines += [f"  {r['name']:<{width}}  {r['unit']:<6}  {r['meaning']}" + (f" ({r['needs']})" if r["needs"] else "")
              for r in rows]
    lines += ["", "  Group size: extreme_spread is the largest distance between two impacts of a burst (what a range "
              "measures on paper; it grows with the rounds and is ruled by the two wildest shots); mean_radius is the "
              "mean distance of the impacts from their MPI (stable, uses every shot; the better statistic to compare "
              "designs). group_r50 / group_r90 are the radii about the MPI holding half / 90 % of the impacts.",
              "  theta_end is the pitch at t_end, not any shot's direction; the climb a shot sees is climb_last (and "
              "each shot's shot angle).",
              "  Also understood as a hint: " + ", ".join(f"{k} -> {'/'.join(v)}" for k, v in SYNONYMS.items())]
    _emit(args, {"outputs": rows}, rows, lambda: "\n".join(lines))
    return 0


def cmd_paper(args: argparse.Namespace) -> int:
    from ..analyses.paper import reproduce

    sc = resolve(args)
    if sc.model != "planar":
        raise UsageError("shoulderfire paper: the paper's study is of the planar model; drop --model spatial")
    cmp = reproduce(None if sc["no_figures"] else sc["outdir"], sc.params, sc.burst, threads=sc.threads,
                    **sc.solve_kw)
    data = {"range_m": cmp.oat.range_m, "ours": cmp.oat.spread, "paper": cmp.paper_spread,
            "ranking_ours": cmp.oat.ranking, "ranking_paper": cmp.paper_ranking, "figures": cmp.figures}
    rows = [{"parameter": n, "ours_m": cmp.oat.spread[n], "paper_m": cmp.paper_spread[n]} for n in cmp.oat.names]
    _emit(args, data, rows, cmp.table)
    for path in cmp.figures.values():
        print(f"wrote {path}", file=sys.stderr)
    return 0 if cmp.oat.n_failed == 0 else 1


def cmd_explore(args: argparse.Namespace) -> int:
    from ..explorer.app import serve
    from ..util.validation import integer as check_integer

    port = check_integer("--port", 0 if args.port is None else args.port, low=0, high=65535)
    serve(args.host or "127.0.0.1", port, open_browser=not args.no_browser)
    return 0


def cmd_range_card(args: argparse.Namespace) -> int:
    from ..analyses.range_card import range_card

    sc = resolve(args)
    res = range_card(sc.params, sc.burst, ranges=sc["ranges"], target=sc.target, dists=_drawn(sc),
                     n=sc["n"], seed=sc["seed"] if sc["n"] > 1 else None, progress=sc.progress, threads=sc.threads,
                     **sc.solve_kw)
    record = res.to_dict()
    if args.csv is not None and args.csv != "-":
        res.to_csv(args.csv, comment=csv_record_line(args))
        args.csv = None  # written with its units in the header; _emit writes the rest
    _emit(args, record, res.rows(), res.report)
    _save_plot(args, lambda: res.plot())
    return 0


def cmd_band(args: argparse.Namespace) -> int:
    from ..analyses.prediction import population_band
    from ..inputs.population import Gaussian

    sc = resolve(args)
    pop = _drawn(sc)
    if not isinstance(pop, Gaussian) or not pop.replicates:
        raise UsageError("shoulderfire band: give --population, a population file with its own uncertainty "
                         "(shoulderfire population FIT.json ... --out FILE.json)")
    band = population_band(pop, sc["output"], sc.params, sc.burst, stat=sc["stat"], n=sc["n"], level=sc["level"],
                           seed=sc["seed"], range_m=sc["range_m"], target=sc.target, threads=sc.threads,
                           pool=sc["pool"] or None, **sc.solve_kw)
    text = (f"{band.output} over the population: {band.value:.6g} {band.unit}; {100 * band.level:g} % band "
            f"{band.low:.6g} to {band.high:.6g} {band.unit}\n  over its {len(pop.replicates)} replicates; "
            f"{band.solves:,} solves, the smallest effective sample {band.ess:.0f} shooters"
            + (f"; {band.n_failed} shooters failed to solve" if band.n_failed else ""))
    _emit(args, {"band": band.to_dict()}, [band.to_dict()], lambda: text)
    return 0


COMMAND_FUNCTIONS: Dict[str, Callable[[argparse.Namespace], int]] = {
    "simulate": cmd_simulate, "sensitivity": cmd_sensitivity, "montecarlo": cmd_montecarlo, "sobol": cmd_sobol,
    "morris": cmd_morris, "calibrate": cmd_calibrate, "population": cmd_population, "optimize": cmd_optimize,
    "paper": cmd_paper, "compare": cmd_compare, "outputs": cmd_outputs, "range-card": cmd_range_card,
    "explore": cmd_explore, "band": cmd_band,
}


def _inputs(args: argparse.Namespace) -> List[Any]:
    """The files a run reads: the scenario file, and the data, fits, population and
    pressure curve given on the command line or in it."""
    def each(what: str, value: Any) -> List[Any]:
        return [(what, v) for v in value] if isinstance(value, list) else [(what, value)]

    inputs = [("--config", getattr(args, "config", None)), *each("DATA.csv", getattr(args, "data", None)),
              *each("FIT.json", getattr(args, "fits", None)), ("--population", getattr(args, "population", None)),
              ("--pressure", getattr(args, "pressure", None))]
    inputs += [("SCENARIO", path) for path in getattr(args, "scenarios_files", None) or []]
    if getattr(args, "config", None) and args.command == "population":  # its fits, recorded or in a table
        from .records import population_config

        inputs += each("the recorded FIT.json", population_config(args.config).get("fits", []))
    elif getattr(args, "config", None) and args.command != "compare":  # compare's is a result file: its cases'
        cfg = config.load(args.config)
        inputs += [*each("the scenario's calibrate.data", cfg.get("calibrate", {}).get("data")),
                   ("the scenario's ammunition.pressure", cfg.get("ammunition", {}).get("pressure"))]
    return inputs


def check_outputs(args: argparse.Namespace) -> None:
    """Every output path is checked before any work, by one rule (``_io.check_outputs``):
    not empty, not a directory, not an input, not another output of the run."""
    figures = [("--plot", getattr(args, "plot", None)), ("--track", getattr(args, "track", None))]
    outputs = [("--json", getattr(args, "json", None)), ("--csv", getattr(args, "csv", None)), *figures]
    for option in ("history", "parquet"):
        if hasattr(args, option):
            outputs.append((f"--{option}", getattr(args, option)))
    outdir = getattr(args, "outdir", None)
    if outdir is not None and not getattr(args, "no_figures", False):
        if not outdir.strip():
            raise InputError("--outdir: an empty path; give a folder")
        # The same rule as for files: the output (here a folder) is made, the folder it goes in must exist.
        if os.path.exists(outdir) and not os.path.isdir(outdir):
            raise InputError(f"--outdir {outdir!r} exists and is not a directory")
        parent = os.path.dirname(os.path.abspath(outdir))
        if not os.path.isdir(parent):
            raise InputError(f"--outdir {outdir!r}: the folder {parent!r} does not exist")
        os.makedirs(outdir, exist_ok=True)
        outputs += [("--outdir", os.path.join(outdir, name)) for name in ("figure3.png", "figure5.png")]
    check_io(outputs, _inputs(args))
    for _, path in figures:
        if path:
            from ..plots.plotting import check_format

            check_format(path)


def _show_warning(message, category, filename, lineno, file=None, line=None) -> None:
    """Warnings as one line on stderr, like the errors (no file names of the package)."""
    print(f"shoulderfire: warning: {message}", file=sys.stderr)


def main(argv: Optional[Sequence[str]] = None) -> int:
    """Run the command line; returns the exit code (0 ok, 1 a solve failed, 2 usage error)."""
    import warnings

    closed = sys.stderr is None  # `2>&-`: print(file=None) would write the warnings into stdout's JSON
    if closed:
        sys.stderr = open(os.devnull, "w")
    handlers = catch_termination()
    try:
        with warnings.catch_warnings():
            warnings.showwarning = _show_warning
            return _main(argv)
    finally:
        for signum, previous in handlers.items():
            signal.signal(signum, previous)
        if closed:
            sys.stderr.close()
            sys.stderr = None


def _main(argv: Optional[Sequence[str]]) -> int:
    parser = build_parser()
    try:
        args = parser.parse_args(list(sys.argv[1:] if argv is None else argv))
        if args.command is None:
            parser.print_help()
            return 2
        args.scenarios = []  # what the command resolves, for its result's provenance
        # What a command opens (a Dask cluster) is closed when it ends, whatever happens.
        args.resources = contextlib.ExitStack()
        if os.environ.get("SHOULDERFIRE_MEMORY_LIMIT"):  # a bad one is the user's to fix: exit 2, named
            from ..util.validation import memory_limit

            memory_limit()
        check_outputs(args)
        with args.resources:
            return int(args.func(args))
    except Terminated as exc:
        print(f"shoulderfire: stopped by {signal.Signals(exc.signum).name}", file=sys.stderr)
        return 128 + exc.signum
    except KeyboardInterrupt:
        print("shoulderfire: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:  # the reader left (`| head`): stop quietly, as Unix tools do
        sys.stdout = open(os.devnull, "w")
        return 0
    except UsageError as exc:
        print(f"{exc}", file=sys.stderr)
        return 2
    except SolveError as exc:
        print(f"shoulderfire: solve failed: {exc}", file=sys.stderr)
        return 1
    except MemoryError as exc:  # InputTooLargeError, or numpy's own
        print(f"shoulderfire: error: out of memory: {exc or 'the request is too large'}", file=sys.stderr)
        return 2
    except (InputError, OSError, ImportError) as exc:  # InputTypeError included; a bare TypeError is a bug
        print(f"shoulderfire: error: {exc}", file=sys.stderr)
        return 2
    except Exception as exc:  # a bug of ours: still one line, and how to see more
        if os.environ.get("SHOULDERFIRE_DEBUG"):
            raise
        print(f"shoulderfire: internal error: {type(exc).__name__}: {exc} (a bug: please report it with the "
              "command; SHOULDERFIRE_DEBUG=1 shows the traceback)", file=sys.stderr)
        return 3


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
