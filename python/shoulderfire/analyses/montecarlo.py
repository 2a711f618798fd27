"""Monte Carlo dispersion over a population of shooters.

Samples are drawn in fixed blocks of :data:`BLOCK` rows, block ``b`` from its own
``SeedSequence(entropy, spawn_key=(b,))``, and every statistic is reduced per block
and merged in block order. A result therefore depends only on the seed and ``n``:
not on ``chunk``, the thread count or (issue 5) the executor.
"""
from __future__ import annotations

import itertools
import math
import sys
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from typing import Any, Dict, List, Mapping, Optional, Sequence, Tuple, Union

import numpy as np

from .. import _core
from ..inputs.burst import Burst
from ..inputs.distributions import Distribution
from ..inputs.params import Params, model_params
from ..inputs.population import Independent, Population
from ..metrics.outputs import At
from ..solve.simulation import Status
from ..util._repr import ShortRepr
from ..util.errors import InputError
from ..util.parallel import check_executor, map_ordered
from ..util.progress import bar as progress_bar
from ..util.sketch import QuantileSketch
from ..util.validation import check_memory, choice, integer
from ..util.validation import threads as check_threads
from .doe import evaluate, population
from .streaming import OUTPUT_KEY, Accumulator, Centers, Context, Rows, block_stats

#: Rows per seeding/reduction block; `chunk` is rounded up to a multiple of it.
BLOCK = 4096
PERCENTILES = (1, 5, 25, 50, 75, 95, 99)


def normalize_seed(seed: Union[None, int, np.random.SeedSequence, np.random.Generator]) -> np.random.SeedSequence:
    """One place that turns ``seed`` (None, int, SeedSequence or Generator) into a SeedSequence."""
    if seed is None or isinstance(seed, (int, np.integer)) and not isinstance(seed, bool):
        if seed is not None and seed < 0:
            raise InputError(f"`seed` must be >= 0, got {seed}")
        return np.random.SeedSequence(None if seed is None else int(seed))
    if isinstance(seed, np.random.SeedSequence):
        return seed
    if isinstance(seed, np.random.Generator):
        return np.random.SeedSequence(seed.integers(0, 2**63, size=4).tolist())
    raise InputError(f"`seed` must be None, an int, a SeedSequence or a Generator, got {seed!r}")


def _summary(acc: Accumulator, range_m: float, target: Any) -> Dict[str, Any]:
    """The run's summary from its merged statistics (see :mod:`.streaming`)."""
    q = np.array(PERCENTILES) / 100.0
    theta, peaks, impacts, spread = acc["theta"], acc["peaks"], acc["impacts_all"], acc["burst_spread"]
    impact_sketch, counts = acc["impact_sketch"], acc["status_counts"].counts
    mpi = float(impacts.mean[0]) if impacts.n[0] else math.nan
    r50 = impact_sketch.median_abs_deviation_from(mpi)
    cep50 = impact_sketch.median_abs_deviation_from(0.0)
    rel, c = impact_sketch.rel_acc, acc.ctx.centers.impact
    return {
        "n_ok": int(counts[Status.SUCCESS]),
        "failures": {Status(i).name.lower(): int(k) for i, k in enumerate(counts) if i != Status.SUCCESS},
        "theta_end": {"mean": float(theta.mean[0]), "sd": float(theta.sd[0]),
                      "percentiles": dict(zip(PERCENTILES, acc["theta_sketch"].quantile(q).tolist()))},
        "peak_recoil": {"mean": float(peaks.mean[0]), "sd": float(peaks.sd[0])},
        "peak_pitch": {"mean": float(peaks.mean[1]), "sd": float(peaks.sd[1])},
        "impact": {
            "range_m": range_m,
            "mpi": mpi,
            "vertical_sd": float(impacts.sd[0]),
            "r50": r50,
            "cep50": cep50,
            # The sketch's guarantee for these two (m): rel_acc (R + |point - center|).
            "r50_error_bound": rel * (r50 + abs(mpi - c)),
            "cep50_error_bound": rel * (cep50 + abs(c)),
            "min": acc["impact_range"].low, "max": acc["impact_range"].high,
            "per_shot_mean": acc["shots"].mean.tolist(), "per_shot_sd": acc["shots"].sd.tolist(),
        },
        "burst_spread": {"mean": float(spread.mean[0]), "sd": float(spread.sd[0]),
                         "p50": float(acc["spread_sketch"].quantile(0.5)[0]),
                         "p95": float(acc["spread_sketch"].quantile(0.95)[0])},
        "group": _group(acc, range_m),
        "outputs": _outputs(acc),
        **({"hits": _hits(acc, target)} if target is not None else {}),
    }


def _group(acc: Accumulator, range_m: float) -> Dict[str, Any]:
    """The two-dimensional group of every impact of the population (m)."""
    points, extreme, rounds = acc["points"], acc["extreme"], acc.ctx.rounds
    mpi = (float(points.mean[0]), float(points.mean[1]))
    ps, es, aim = acc["point_sketch"], acc["extreme_sketch"], acc["aim_sketch"]
    r50, r90 = ps.radius_quantile(mpi, 0.5), ps.radius_quantile(mpi, 0.9)
    mean_r = ps.mean_radius(mpi)
    cep = aim.quantile(0.5)[0]
    track = acc["track"].mean.reshape(rounds, 2)
    track_sd = acc["track"].sd.reshape(rounds, 2)
    return {
        "range_m": range_m, "mpi_h": mpi[0], "mpi_v": mpi[1],
        "sd_h": float(points.sd[0]), "sd_v": float(points.sd[1]),
        "mean_radius": mean_r, "r50": r50, "r90": r90, "cep50": float(cep),
        # The point sketch's guarantee (see PointSketch), and the 1-D sketch's for CEP50 (m).
        "mean_radius_error_bound": ps.error_bound(mean_r, mpi), "r50_error_bound": ps.error_bound(r50, mpi),
        "r90_error_bound": ps.error_bound(r90, mpi), "cep50_error_bound": aim.rel_acc * cep,
        "extreme_spread": {"mean": float(extreme.mean[0]), "sd": float(extreme.sd[0]),
                           **{f"p{p}": float(es.quantile(p / 100)[0]) for p in (5, 50, 95)}},
        "track_h": track[:, 0].tolist(), "track_v": track[:, 1].tolist(),
        "track_sd_h": track_sd[:, 0].tolist(), "track_sd_v": track_sd[:, 1].tolist(),
    }


def _outputs(acc: Accumulator) -> Dict[str, Any]:
    """Each summarised registry output: mean, sd (exact) and percentiles (sketch), in its unit."""
    from ..metrics.outputs import OUTPUTS

    q = np.array(PERCENTILES) / 100.0
    out = {}
    for name, _ in acc.ctx.centers.outputs:
        m, sk = acc[OUTPUT_KEY + name], acc[f"{OUTPUT_KEY}{name}:sketch"]
        out[name] = {"unit": OUTPUTS[name].unit, "mean": float(m.mean[0]), "sd": float(m.sd[0]),
                     "percentiles": dict(zip(PERCENTILES, sk.quantile(q).tolist()))}
    return out


def _hits(acc: Accumulator, target: Any) -> Dict[str, Any]:
    """Hit probabilities averaged over the population (exact means)."""
    burst = acc["hit_burst"].mean
    return {"target": target.as_dict(), "per_shot": acc["hits"].mean.tolist(), "expected": float(burst[0]),
            "any": float(burst[1])}


@dataclass(frozen=True)
class _Plan:
    """Everything a chunk needs, picklable (executors send it to workers)."""

    params: Params
    burst: Burst
    names: Tuple[str, ...]
    population: Population
    entropy: Any
    spawn_key: Tuple[int, ...]
    n: int
    solve_kw: Tuple[Tuple[str, Any], ...]
    threads: Optional[int]
    #: Registry outputs summarised besides the fixed statistics, and where they are measured.
    outputs: Tuple[str, ...] = ()
    at: At = At()

    def block_samples(self, b: int) -> np.ndarray:
        """The (rows, d) samples of block b, the same whoever draws them."""
        rows = min(BLOCK, self.n - b * BLOCK)
        ss = np.random.SeedSequence(self.entropy, spawn_key=self.spawn_key + (b,))
        u = np.random.Generator(np.random.PCG64(ss)).random((BLOCK, self.population.width))[:rows]
        return self.population.draw(u)


def _solve_blocks(plan: _Plan, first: int, last: int) -> Tuple[np.ndarray, Dict[str, np.ndarray]]:
    """The samples of blocks [first, last) and their outputs, in one batch (error
    messages give the sample's index in the whole run)."""
    x = np.concatenate([plan.block_samples(b) for b in range(first, last)])
    batch = evaluate({n: x[:, j] for j, n in enumerate(plan.names)}, plan.params, plan.burst,
                     threads=plan.threads, row_offset=first * BLOCK, **dict(plan.solve_kw))
    out = {key: getattr(batch, key) for key in _kept(batch.model)}
    out.update({OUTPUT_KEY + name: batch.output(name, plan.at) for name in plan.outputs})
    return x, out


def _reduce_blocks(first: int, last: int, x: np.ndarray, out: Dict[str, np.ndarray], at: At,
                   ctx: Context, keep: bool):
    # Moments block by block; the chunk's sketches in one pass (counts add up the same).
    blocks = [Rows.of({k: v[lo:lo + BLOCK] for k, v in out.items()}, at, ctx.centers)
              for lo in range(0, (last - first) * BLOCK, BLOCK)]
    chunk = Rows.concat(blocks)
    stats = [block_stats(rows, ctx, chunk if i == 0 else None) for i, rows in enumerate(blocks)]
    return stats, ((x, out) if keep else None)


def _run_chunk(plan: _Plan, first: int, last: int, at: At, keep: bool, ctx: Context):
    """Solve blocks [first, last) in one batch: the unit of work sent to an executor.

    Returns the per-block statistics (small) and, with ``keep``, the samples and outputs.
    """
    x, out = _solve_blocks(plan, first, last)
    return _reduce_blocks(first, last, x, out, at, ctx, keep)


KEPT_OUTPUTS = ("theta_end", "shot_angles", "launch_angles", "peak_recoil", "peak_pitch", "status")
#: The registry outputs a run summarises by default: the climb and what the shooter's body takes.
DEFAULT_OUTPUTS = ("climb_last", "peak_shoulder_force", "shoulder_impulse", "energy_absorbed")
#: What a spatial run keeps besides.
KEPT_SPATIAL = ("shot_angles_h", "launch_angles_h", "psi_end", "peak_yaw")


def _kept(model: str) -> Tuple[str, ...]:
    return KEPT_OUTPUTS + (KEPT_SPATIAL if model == "spatial" else ())


def _record(params: Params, burst: Burst, pop: Population, n: int, entropy: Any,
            range_m: float, chunk: int, target: Any, outputs: Sequence[str], solve_kw: Mapping[str, Any]) -> Dict:
    """The scenario tables of a run from the API's arguments: what ``--config`` reads back
    (independent marginals as ``dists``, any other population as its spec)."""
    drawn = {"dists": {nm: d.as_spec() for nm, d in pop.dists.items()}} if isinstance(pop, Independent) else \
        {"population": pop.as_spec()}
    tables: Dict[str, Any] = {"params": {"model": params.MODEL, **params.as_dict()}, "burst": burst.as_table(),
                              "solver": dict(solve_kw),
                              "montecarlo": {"n": int(n), "seed": int(entropy), "range_m": float(range_m),
                                             "chunk": int(chunk), "outputs": list(outputs), **drawn}}
    if target is not None and hasattr(target, "as_dict") and not hasattr(target, "flight"):
        tables["target"] = target.as_dict()
    return tables


def run(params: Optional[Params] = None, burst: Optional[Burst] = None, *,
        dists: Mapping[str, Any], n: int, seed: Any = None, range_m: float = 100.0,
        chunk: int = 65536, progress: bool = True, keep: str = "summary",
        threads: Optional[int] = None, executor: Any = None, model: Optional[str] = None,
        target: Any = None, outputs: Sequence[str] = DEFAULT_OUTPUTS, parquet: Optional[str] = None,
        record: Optional[Mapping[str, Any]] = None, **solve_kw: Any) -> "MonteCarloResult":
    """Monte Carlo over shooter (and shot) variability.

    Parameters
    ----------
    params, burst : optional
        The nominal shooter and burst; distributions default to their values.
    dists : mapping name -> distribution, or a Population
        Any field of the model's parameters (the yaw fields with the spatial model)
        or ``impulse``, ``duration``, ``rate_rpm``, ``barrel_time``,
        each a :class:`~shoulderfire.inputs.distributions.Normal`, ``LogNormal``, ``Uniform``, a mapping
        ``{"dist": "normal", "rel_sd": 0.1}`` or a string ``"normal:rel_sd=0.1"`` (the field's units);
        or a joint :class:`~shoulderfire.inputs.population.Population` (correlated, empirical, mixed).
    n : int
        Number of shooters (trajectories).
    seed : None, int, SeedSequence or Generator
        Reproducibility; the result does not depend on ``chunk`` or ``threads``.
    range_m : float
        Target range for the impact pattern (m).
    chunk : int
        Trajectories per batch (rounded up to a multiple of 4096). Memory with
        ``keep="summary"`` is bounded by it, whatever ``n``.
    progress : bool
        A tqdm progress bar on stderr when it is a terminal and the run is long.
    keep : {"summary", "all"}
        ``"all"`` also returns every sample and output (memory grows with n).
    executor : optional
        Run the chunks on a ``concurrent.futures`` executor or a
        ``dask.distributed.Client``; only per-block summaries travel back (and the
        samples with ``keep="all"``). The numbers are identical to a local run.
    model : {"planar", "spatial"}, optional
        The model; by default that of ``params``.
    target : shoulderfire.Target, optional
        Adds the population's hit probabilities on it (``summary["hits"]``).
    outputs : sequence of str
        Registry outputs (:data:`shoulderfire.OUTPUTS`) summarised in
        ``summary["outputs"]`` (mean, sd, percentiles, in the output's unit): by default
        the climb at the last shot, the shoulder's peak force, its impulse and the energy the
        body absorbs; a burst whose operating group times the shots adds ``short_stroke``.
    parquet : str or pathlib.Path, optional
        Stream every shooter's draws and outputs to this Parquet file (needs pyarrow),
        one row group per chunk: memory stays bounded by ``chunk`` however large ``n``
        (unlike ``keep="all"``). Columns, SI with the unit in the name: the drawn fields
        (``K1_N_m``, ``impulse_N_s``, ...; each column's exact unit in its metadata),
        ``status``, ``theta_end_rad``, ``peak_recoil_m``, ``peak_pitch_rad``,
        ``shotK_angle_rad`` (and the spatial model's yaw and ``shotK_h_angle_rad``), and
        each summarised output. The file's metadata records what made it (the version and
        the scenario tables, the seed and the distributions among them):
        ``shoulderfire montecarlo --config FILE.parquet`` replays it.
    record : mapping, optional
        The scenario tables to record in the Parquet file (the command line passes its
        own); by default built from these arguments.

    Returns
    -------
    MonteCarloResult
    """
    params = model_params(params, model)
    burst = Burst() if burst is None else burst
    pop = population(dists, params, burst)
    names = pop.names
    n = integer("n", n)
    chunk = integer("chunk", chunk)
    choice("keep", keep, ("summary", "all"))
    at = At.of(range_m, target)
    range_m = at.range_m
    threads = check_threads(threads)
    summarised = _check_outputs(outputs, params.MODEL, at, burst.cycles)
    if keep == "all":  # every draw and output stays in memory: size it before the first solve
        _check_keep_all(n, len(names), params.MODEL, len(summarised), burst.rounds)
    check_executor(executor)  # every check before the Parquet stream opens: a refusal leaves no file
    ss = normalize_seed(seed)
    writer = None if parquet is None else _population_writer(
        parquet, names, burst.rounds, params.MODEL, summarised,
        record if record is not None else _record(params, burst, pop, n, ss.entropy, range_m, chunk, target,
                                                  outputs, solve_kw))
    plan = _Plan(params=params, burst=burst, names=names, population=pop, entropy=ss.entropy,
                 spawn_key=tuple(ss.spawn_key), n=int(n), solve_kw=tuple(sorted(solve_kw.items())),
                 threads=threads, outputs=summarised, at=at)
    acc, kept = _stream(plan, int(chunk), executor, writer, keep == "all", progress)
    samples, kept_out = _gathered(kept, names, params.MODEL, summarised) if keep == "all" else (None, None)
    return MonteCarloResult(n=n, names=names, population=pop, seed_entropy=ss.entropy,
                            summary=_summary(acc, range_m, at.target), samples=samples, outputs=kept_out,
                            theta_sketch=acc["theta_sketch"], impact_sketch=acc["impact_sketch"], rounds=burst.rounds,
                            range_m=range_m, model=params.MODEL, target=at.target, t_end=_end_of(burst, solve_kw))


def _end_of(burst: Burst, solve_kw: Mapping[str, Any]) -> Optional[float]:
    """The one time every row's theta_end is measured at, where it is not the fixed-rate
    default: the t_end given, or a cycling burst's default end (s)."""
    given = solve_kw.get("t_end")
    if given is not None:
        return float(given)
    if burst.cycles:
        from ..solve.cycling import cycle_t_end

        return cycle_t_end(burst)
    return None


def _check_keep_all(n: int, n_names: int, model: str, n_outputs: int, rounds: int) -> None:
    """Refuse a keep='all' run whose rows would not fit in memory, before any solve."""
    per_row = 8 * (n_names + len(_kept(model)) + n_outputs
                   + rounds * (4 if model == "spatial" else 2))  # bore and launch angles
    check_memory("keep='all'", n, per_row, "use keep='summary' (the statistics, in memory bounded by `chunk`), "
                 "or stream the rows to a file (parquet=...)")


def _population_writer(parquet: Any, names: Sequence[str], rounds: int, model: str, summarised: Sequence[str],
                       record: Mapping[str, Any]) -> Any:
    """The Parquet stream of a population's rows, its inputs in the file's metadata."""
    from ..util.validation import path as check_path
    from .export import PopulationWriter

    return PopulationWriter(check_path("parquet", parquet), names, rounds, model, summarised, OUTPUT_KEY,
                            {"shoulderfire": {"version": _core.__version__, "command": "montecarlo"},
                             "inputs": dict(record)})


def _stream(plan: "_Plan", chunk: int, executor: Any, writer: Any, keep_all: bool,
            progress: bool) -> Tuple["Accumulator", List[Tuple[np.ndarray, Dict[str, np.ndarray]]]]:
    """Solve and reduce the plan's blocks in order, chunk by chunk (two in flight locally),
    merging their statistics, writing the rows to ``writer`` and keeping them when asked;
    (the merged statistics, the kept chunks)."""
    at, burst, range_m, n = plan.at, plan.burst, plan.at.range_m, plan.n
    blocks_per_chunk = max(1, -(-chunk // BLOCK))
    n_blocks = -(-n // BLOCK)
    kept: List[Tuple[np.ndarray, Dict[str, np.ndarray]]] = []
    bar = progress_bar(progress, n, "Monte Carlo", unit="traj")
    local = None
    rows = keep_all or writer is not None  # the chunks bring their rows back
    finished = False
    try:
        # Block 0 first: it fixes the sketches' centers for every later block.
        x0, out0 = next(map_ordered(_solve_blocks, [(plan, 0, 1)], executor))
        ctx = Context(rounds=burst.rounds, centers=Centers.of_block(out0, range_m))
        acc = Accumulator(ctx)
        first_part = [_reduce_blocks(0, 1, x0, out0, at, ctx, rows)]
        tasks = ((plan, first, min(first + blocks_per_chunk, n_blocks), at, rows, ctx)
                 for first in range(1, n_blocks, blocks_per_chunk))
        # Locally, two chunks are in flight on threads: while one is reduced (numpy, with
        # the GIL), the other solves (without it), so the cores stay busy. The numbers do
        # not depend on it (blocks are merged in order whoever computed them).
        if executor is None:
            local = ThreadPoolExecutor(2)
        chunks = map_ordered(_run_chunk, tasks, executor or local, max_in_flight=2 if local else 64)
        for stats, part in itertools.chain(first_part, chunks):
            for b in stats:
                acc.merge(b)
            if part is not None and writer is not None:
                writer.write(*part)
            if part is not None and keep_all:
                kept.append(part)
            bar.update(int(sum(b["status_counts"].counts.sum() for b in stats)))
        finished = True
    finally:
        bar.close()
        if writer is not None:
            writer.close(ok=finished)
        if local is not None:  # on an error or Ctrl-C, do not wait for the chunk in flight
            local.shutdown(wait=sys.exc_info()[0] is None, cancel_futures=True)
    return acc, kept


def _gathered(kept: List[Tuple[np.ndarray, Dict[str, np.ndarray]]], names: Sequence[str], model: str,
              summarised: Sequence[str]) -> Tuple[Dict[str, np.ndarray], Dict[str, np.ndarray]]:
    """The kept chunks joined: (the draws by field, the kept outputs by name)."""
    xs = np.concatenate([k[0] for k in kept])
    samples = {nm: xs[:, j] for j, nm in enumerate(names)}
    kept_out = {key: np.concatenate([k[1][key] for k in kept]) for key in _kept(model)}
    kept_out.update({name: np.concatenate([k[1][OUTPUT_KEY + name] for k in kept]) for name in summarised})
    return samples, kept_out


def _check_outputs(outputs: Any, model: str, at: At, cycles: bool = False) -> Tuple[str, ...]:
    """The registry outputs to summarise, checked before any work; a population of cycling
    weapons (``cycles``) reports the fraction that short-stroked too."""
    from ..metrics.outputs import get as get_output

    if isinstance(outputs, str):
        outputs = (outputs,)
    try:
        names = tuple(get_output(o, "outputs", model=model, at=at).name for o in outputs)
    except TypeError:
        raise InputError(f"`outputs` must be a sequence of output names, got {outputs!r}") from None
    if len(set(names)) != len(names):
        raise InputError(f"`outputs` names an output twice: {list(names)}")
    return names + (("short_stroke",) if cycles and "short_stroke" not in names else ())


@dataclass(frozen=True, repr=False)
class MonteCarloResult(ShortRepr):
    """Dispersion of a population of shooters.

    Attributes
    ----------
    summary : dict
        ``theta_end`` (rad: mean, sd, percentiles 1..99), ``peak_recoil`` (m),
        ``peak_pitch`` (rad), ``impact`` at ``range_m`` (m: mean point of impact
        ``mpi``, ``vertical_sd``, ``r50`` = median distance of the shots from the
        MPI, ``cep50`` = the same about the aim point, per-shot mean and sd),
        ``burst_spread`` (m: each shooter's max - min impact offset), ``failures``
        (count per failure status) and ``n_ok``. Percentiles, R50 and CEP50 come
        from quantile sketches centred on block 0's means: a percentile is within
        1e-4 x its distance from that center, R50 within 1e-4 x (R50 + abs(MPI - center))
        (``r50_error_bound``, likewise ``cep50_error_bound``), so they are accurate
        relative to the spread however small it is. Means and sds are exact.
    samples : dict name -> ndarray (n,) or None
        The drawn values (``keep="all"``).
    outputs : dict or None
        ``theta_end``, ``shot_angles``, ``launch_angles``, ``peak_recoil``, ``peak_pitch``,
        ``status`` (and for the spatial model ``shot_angles_h``, ``launch_angles_h``,
        ``psi_end``, ``peak_yaw``) and each
        summarised registry output, per shooter (``keep="all"``).
    seed_entropy : int
        Pass as ``seed`` to reproduce the run.
    population : shoulderfire.inputs.population.Population
        What the shooters were drawn from (``dists`` are its marginals when independent).
    t_end : float or None
        Where every row's theta_end is measured (s): the t_end given, or a cycling burst's
        default end (one for every row); None for the fixed-rate default (rounds x 60 / rate).
    """

    n: int
    names: Tuple[str, ...]
    population: Population
    seed_entropy: Any
    summary: Dict[str, Any]
    samples: Optional[Dict[str, np.ndarray]]
    outputs: Optional[Dict[str, np.ndarray]]
    theta_sketch: QuantileSketch = field(repr=False)
    impact_sketch: QuantileSketch = field(repr=False)
    rounds: int = 3
    range_m: float = 100.0
    model: str = "planar"
    target: Any = None
    t_end: Optional[float] = None

    @property
    def dists(self) -> Dict[str, Distribution]:
        """The marginals of an independent population (empty for a joint one: see
        ``population``)."""
        return dict(self.population.dists) if isinstance(self.population, Independent) else {}

    def _repr_items(self) -> list:
        th, imp = self.summary["theta_end"], self.summary["impact"]
        return [("n", f"{self.n:,}"), ("model", self.model), ("solved", f"{self.summary['n_ok']:,}"),
                ("theta_end", f"{1e3 * th['mean']:.4g} +- {1e3 * th['sd']:.3g} mrad"),
                (f"vertical MPI at {self.range_m:g} m", f"{imp['mpi']:.4g} m"), ("varied", ", ".join(self.names)),
                ("seed_entropy", str(self.seed_entropy))]

    def report(self) -> str:
        """The headline statistics, each with its unit and what it is about."""
        s = self.summary
        th, imp, bs = s["theta_end"], s["impact"], s["burst_spread"]
        r = imp["range_m"]
        reps = len(getattr(self.population, "replicates", ()))
        lines = [f"Monte Carlo: {self.n:,} shooters; seed entropy {self.seed_entropy}",
                 "  varied: " + self.population.describe(),
                 *([f"  (drawn from the population's estimate; its {reps} replicates are not used here: "
                    "shoulderfire band, or population_band, gives a statistic's band over them)"] if reps else []),
                 "",
                 f"  {'theta_end mean +- sd':<34}{1e3 * th['mean']:>10.4f} +- {1e3 * th['sd']:.4f} mrad"
                 + (f" (every row at t_end = {self.t_end:g} s)" if self.t_end is not None else ""),
                 f"  {'theta_end P5 / P50 / P95':<34}{1e3 * th['percentiles'][5]:>10.4f} / "
                 f"{1e3 * th['percentiles'][50]:.4f} / {1e3 * th['percentiles'][95]:.4f} mrad",
                 f"  Vertical impacts at {r:g} m (v, + up), all shots of all shooters:",
                 f"  {'MPI (mean vertical offset)':<34}{imp['mpi']:>10.4f} m",
                 f"  {'sd of the vertical offsets':<34}{imp['vertical_sd']:>10.4f} m",
                 f"  {'R50: median |v - MPI|':<34}{imp['r50']:>10.4f} m (half the shots within it of the MPI)",
                 f"  {'CEP50: median |v|':<34}{imp['cep50']:>10.4f} m (half within it of the aim point)",
                 f"  {'burst spread max - min v, mean':<34}{bs['mean']:>10.4f} m (P95 {bs['p95']:.4f} m)",
                 f"  {'peak recoil mean +- sd':<34}{1e3 * s['peak_recoil']['mean']:>10.3f} +- "
                 f"{1e3 * s['peak_recoil']['sd']:.3f} mm",
                 f"  {'solved / failed':<34}{s['n_ok']:>10,} / {self.n - s['n_ok']:,}"
                 + "".join(f"; {k.replace('_', ' ')}: {v:,}" for k, v in s["failures"].items() if v)]
        if "short_stroke" in s.get("outputs", {}):
            lines.append(f"  {'short-stroked bursts':<34}{100 * s['outputs']['short_stroke']['mean']:>10.2f} % "
                         "(fewer rounds fired: the statistics are over the rounds fired, an unfired round is a miss)")
        if s.get("outputs"):
            from ..metrics.outputs import OUTPUTS

            lines += ["", "  Outputs (mean +- sd; P5 / P95):"]
            for name, o in s["outputs"].items():
                out = OUTPUTS[name]
                sc, u = out.display_scale, out.display_unit
                lines.append(f"  {name:<34}{sc * o['mean']:>10.4g} +- {sc * o['sd']:.4g} {u}; "
                             f"{sc * o['percentiles'][5]:.4g} / {sc * o['percentiles'][95]:.4g} {u}")
        if self.model == "spatial":
            g = s["group"]
            es = g["extreme_spread"]
            lines += ["", f"  Group of all impacts at {r:g} m ({self.model} model; h + right, v + up):",
                      f"  {'MPI (h, v)':<34}{g['mpi_h']:>10.4f} m, {g['mpi_v']:.4f} m",
                      f"  {'sd (h, v)':<34}{g['sd_h']:>10.4f} m, {g['sd_v']:.4f} m",
                      f"  {'mean radius about the MPI':<34}{g['mean_radius']:>10.4f} m",
                      f"  {'R50 / R90 about the MPI':<34}{g['r50']:>10.4f} m / {g['r90']:.4f} m "
                      "(radii holding 50 % / 90 % of the shots)",
                      f"  {'CEP50 about the aim point':<34}{g['cep50']:>10.4f} m (radius holding half the shots)",
                      f"  {'extreme spread per burst':<34}{es['mean']:>10.4f} m mean, P95 {es['p95']:.4f} m",
                      f"  {'mean track, shot by shot (h, v)':<34}" + "; ".join(
                          f"{h:.3f}, {v:.3f}" for h, v in zip(g["track_h"], g["track_v"])) + " m"]
        if "hits" in s:
            hs = s["hits"]
            lines += ["", f"  Hits on the target ({self.target.describe()}), population mean:",
                      f"  {'per shot':<34}" + ", ".join(f"{p:.3f}" for p in hs["per_shot"]),
                      f"  {'expected hits per burst':<34}{hs['expected']:>10.4f} of {self.rounds}",
                      f"  {'P(at least one hit)':<34}{hs['any']:>10.4f}"]
        return "\n".join(lines)

    def to_dict(self) -> Dict[str, Any]:
        return {"n": self.n, "seed_entropy": self.seed_entropy,
                "population": self.population.as_spec(),
                **({"replicates_used": False} if getattr(self.population, "replicates", ()) else {}), **self.summary}

    def plot_impacts(self, ax: Any = None, **kw: Any):
        """The burst's impact pattern at the target with its MPI and R50 band (the
        two-dimensional group with R50/R90 circles for the spatial model)."""
        from ..plots.plotting import plot_impacts, plot_pattern

        return (plot_pattern if self.model == "spatial" else plot_impacts)(self, ax=ax, **kw)

    def plot_histogram(self, ax: Any = None, **kw: Any):
        """Histogram of theta_end over the population."""
        from ..plots.plotting import plot_theta_histogram

        return plot_theta_histogram(self, ax=ax, **kw)
