"""The range card: P(hit) against range, for one shooter and for a population.

At each range the shooter's burst (the man-gun motion's launch angles), carried to the
target by the bullet's flight (:class:`~shoulderfire.inputs.flight.Flight`), lands with the
errors of the :class:`~shoulderfire.inputs.flight.ErrorBudget` on the target. The card gives
per range: the first-round P(hit), the expected hits per burst, P(>= 1 hit) and the
distribution of hits (the shared aim and wind errors integrated,
:mod:`shoulderfire.metrics.hits`), the burst's MPI and group size, and the nominal
flight (drop, drift, time of flight, remaining velocity and energy). For a population
each shooter's values are computed and the card gives their mean and the 5-95 % band.
"""
from __future__ import annotations

import csv
import io
import json
from dataclasses import dataclass, field
from typing import Any, Dict, List, Mapping, Optional

import numpy as np

from ..inputs.burst import Burst
from ..inputs.flight import Engagement, ErrorBudget, Flight, check_ranges
from ..inputs.params import Params, model_params
from ..metrics import group
from ..metrics.hits import AtRange, at_range
from ..util._repr import ShortRepr
from ..util.errors import InputError, InputTypeError
from ..util.progress import bar as progress_bar
from ..util.validation import integer

#: The default ranges (m).
DEFAULT_RANGES = "25:600:25"
#: The population band's percentiles.
BAND = (5.0, 95.0)
#: Shooters handled at once when a population's hits are integrated (bounds memory).
_CHUNK = 65536
#: The per-range quantities of the card, with unit and meaning (one home for the table,
#: the CSV and the JSON).
COLUMNS: Dict[str, tuple] = {
    "range_m": ("m", "range"),
    "first": ("1", "first-round P(hit)"),
    "expected": ("hits", "expected hits per burst (a round not fired is a miss)"),
    "any": ("1", "P(>= 1 hit) per burst"),
    "mpi_h": ("m", "burst MPI, horizontal (+ right), over the rounds fired"),
    "mpi_v": ("m", "burst MPI, vertical (+ up), over the rounds fired"),
    "mean_radius": ("m", "burst group mean radius about the MPI (mean impacts), over the rounds fired"),
    "extreme_spread": ("m", "burst group extreme spread (mean impacts), over the rounds fired"),
    "shot_sd_h": ("m", "each shot's own sd, horizontal (dispersion, v0)"),
    "shot_sd_v": ("m", "each shot's own sd, vertical"),
    "shared_sd_h": ("m", "the burst's shared sd, horizontal (aim, wind)"),
    "shared_sd_v": ("m", "the burst's shared sd, vertical (aim)"),
    "drop": ("m", "nominal shot's vertical offset from the point of aim (+ above it, - below: not a drop's "
                  "magnitude)"),
    "drift": ("m", "nominal shot's horizontal offset in the mean crosswind (+ right)"),
    "time": ("s", "time of flight"),
    "velocity": ("m/s", "remaining velocity"),
    "energy": ("J", "remaining energy"),
}
#: The population's columns that get a band.
BANDED = ("first", "expected", "any")


@dataclass(frozen=True, repr=False)
class RangeCard(ShortRepr):
    """A range card (arrays over the ranges).

    Attributes
    ----------
    columns : dict name -> ndarray (ranges,)
        The quantities of :data:`shoulderfire.analyses.range_card.COLUMNS` (for a population: the population's mean).
    distribution : ndarray (ranges, rounds + 1)
        P(exactly k hits) per burst (a population's mean).
    band : dict name -> ndarray (ranges, 2) or None
        For a population: the 5 and 95 % percentiles of the shooters' ``first``,
        ``expected`` and ``any``.
    n : int
        Shooters (1 for one shooter).
    rounds : int
    engagement : Engagement
    model : str
    """

    columns: Dict[str, np.ndarray]
    distribution: np.ndarray
    band: Optional[Dict[str, np.ndarray]]
    n: int
    rounds: int
    engagement: Engagement
    model: str = "planar"
    failed: int = 0
    notes: List[str] = field(default_factory=list)

    @property
    def ranges(self) -> np.ndarray:
        return self.columns["range_m"]

    def _repr_items(self) -> list:
        c = self.columns
        return [("ranges", f"{c['range_m'][0]:g}-{c['range_m'][-1]:g} m ({len(c['range_m'])})"),
                ("shooters", f"{self.n:,}"), ("rounds", str(self.rounds)),
                ("P(>=1 hit)", f"{c['any'][0]:.3f} .. {c['any'][-1]:.3f}")]

    def rows(self) -> List[Dict[str, float]]:
        """One dict per range: every column, the band (``*_p5``, ``*_p95``) and the
        distribution (``p_hits_k``)."""
        out = []
        for j in range(len(self.ranges)):
            row = {k: float(v[j]) for k, v in self.columns.items()}
            if self.band is not None:
                for k, b in self.band.items():
                    row[f"{k}_p{BAND[0]:g}"], row[f"{k}_p{BAND[1]:g}"] = float(b[j, 0]), float(b[j, 1])
            row.update({f"p_hits_{k}": float(p) for k, p in enumerate(self.distribution[j])})
            out.append(row)
        return out

    def to_dict(self) -> Dict[str, Any]:
        e = self.engagement
        return {"n": self.n, "rounds": self.rounds, "model": self.model, "failed": self.failed,
                "target": e.target.as_dict(), "flight": e.flight.as_dict(), "budget": e.budget.as_dict(),
                "sights": e.sights, "units": {k: u for k, (u, _) in COLUMNS.items()}, "rows": self.rows(),
                "notes": list(self.notes)}

    def to_csv(self, path: Optional[str] = None, comment: str = "") -> str:
        """The card as CSV (units in the header, every value to its last digit); written to
        ``path`` when given. ``comment``: a first line (the command line's record of the
        run's inputs, so that ``range-card --config CARD.csv`` replays it)."""
        rows = self.rows()
        units = {k: u for k, (u, _) in COLUMNS.items()}
        head = {k: (f"{k} ({units[k.split('_p')[0]]})" if k.split("_p")[0] in units and units[k.split("_p")[0]]
                    not in ("1",) else k) for k in rows[0]}
        head.update({"range_m": "range (m)"})  # the unit once, not twice
        buf = io.StringIO()
        buf.write(comment)
        w = csv.writer(buf, lineterminator="\n")
        w.writerow(list(head.values()))
        w.writerows([[repr(r[k]) for k in head] for r in rows])
        if path is not None:
            from ..util._io import write_text

            write_text(path, buf.getvalue())
        return buf.getvalue()

    def to_json(self, path: Optional[str] = None) -> str:
        text = json.dumps(self.to_dict(), indent=2)
        if path is not None:
            from ..util._io import write_text

            write_text(path, text + "\n")
        return text

    def report(self) -> str:
        """The printed card: one line per range, units in the header."""
        e = self.engagement
        who = "one shooter" if self.n == 1 else f"a population of {self.n:,} shooters (mean; P5-P95 band)"
        lines = [f"Range card: {self.rounds}-round bursts, {who}, {self.model} model",
                 f"  target: {e.target.describe()}", f"  flight: {e.flight.describe()}",
                 f"  sights: {'at the zero' if e.sights == 'zero' else 'set for each range and the mean wind'}; "
                 f"errors: {e.budget.describe()}", ""]
        band = self.band is not None
        head = f"  {'range':>6} {'P(hit) 1st':>11} {'E[hits]':>8} {'P(>=1)':>7}"
        head += f" {'P(>=1) P5-P95':>14}" if band else ""
        head += f" {'MPI h':>7} {'MPI v':>7} {'ES':>6} {'POA v':>7} {'POA h':>7} {'t':>6} {'v':>5}"
        lines += [head, f"  {'m':>6} {'':>11} {'':>8} {'':>7}" + (f" {'':>14}" if band else "")
                  + f" {'m':>7} {'m':>7} {'m':>6} {'m':>7} {'m':>7} {'s':>6} {'m/s':>5}"]
        c = self.columns
        for j in range(len(self.ranges)):
            line = f"  {c['range_m'][j]:>6g} {c['first'][j]:>11.3f} {c['expected'][j]:>8.3f} {c['any'][j]:>7.3f}"
            if band:
                lo, hi = self.band["any"][j]  # type: ignore[index]
                line += f" {lo:>6.3f}-{hi:<7.3f}"
            line += (f" {c['mpi_h'][j]:>7.3f} {c['mpi_v'][j]:>7.3f} {c['extreme_spread'][j]:>6.3f} "
                     f"{c['drop'][j]:>7.3f} {c['drift'][j]:>7.3f} {c['time'][j]:>6.3f} {c['velocity'][j]:>5.0f}")
            lines.append(line)
        lines += ["", "  P(>=1) integrates the burst's shared aim and wind errors (not the product of the "
                      "per-shot probabilities); ES: extreme spread of the burst's mean impacts;",
                  "  POA v, POA h: the nominal shot's offset from the point of aim at that range (+ up, + right; "
                  "the columns drop and drift)."]
        lines += [f"  note: {n}" for n in self.notes]
        return "\n".join(lines)

    def plot(self, ax: Any = None, **kw: Any):
        """P(hit) against range, first round against burst (see
        :func:`shoulderfire.plots.plotting.plot_range_card`)."""
        from ..plots.plotting import plot_range_card

        return plot_range_card(self, ax=ax, **kw)


def _engagement(target: Any, flight: Any, budget: Any, sights: str) -> Engagement:
    if isinstance(target, Engagement):
        if flight is not None or budget is not None:
            raise InputError("give `flight` and `budget` inside the Engagement, or a Target with them, not both")
        return target
    return Engagement(target="standing" if target is None else target, flight=flight or Flight(),
                      budget=budget or ErrorBudget(), sights=sights)


def _card_columns(found: AtRange) -> Dict[str, np.ndarray]:
    """The per-shooter card values (each (ranges, N)) of the hits at range ``found``."""
    hits, points, rows, shared, shot = found
    g = np.stack([group.columns(p) for p in points], axis=1)  # (N, ranges, 4)
    cols: Dict[str, np.ndarray] = {
        "first": np.stack([h.first for h in hits]), "expected": np.stack([h.expected for h in hits]),
        "any": np.stack([h.any for h in hits]),
        # The group over each burst's rounds fired (metrics.group); a round not fired is a miss.
        "mpi_h": g[..., 0].T, "mpi_v": g[..., 1].T, "mean_radius": g[..., 2].T, "extreme_spread": g[..., 3].T,
        "shot_sd_h": shot[..., 0].T, "shot_sd_v": shot[..., 1].T,
        "shared_sd_h": shared[..., 0].T, "shared_sd_v": shared[..., 1].T,
    }
    for k in ("drop", "drift", "time", "velocity", "energy"):
        cols[k] = np.asarray(getattr(rows, k)).T
    return cols


def range_card(params: Optional[Params] = None, burst: Optional[Burst] = None, *, ranges: Any = DEFAULT_RANGES,
               target: Any = None, flight: Optional[Flight] = None, budget: Optional[ErrorBudget] = None,
               sights: str = "zero", dists: Any = None, n: int = 1, seed: Any = None,
               model: Optional[str] = None, progress: bool = True, threads: Optional[int] = None,
               **solve_kw: Any) -> RangeCard:
    """The range card of one shooter (``n = 1``) or of a population (``n > 1``).

    Parameters
    ----------
    params, burst : optional
        The shooter and the burst (defaults: Table 1 and the default burst).
    ranges : sequence of float or str
        Ranges (m), or ``"start:stop:step"`` (default 25 to 600 m by 25 m).
    target : Target, str or Engagement
        The target (default the standing silhouette; its ``dispersion_mrad`` is the
        per-shot dispersion), a named one, or a whole
        :class:`~shoulderfire.inputs.flight.Engagement`.
    flight : Flight, optional
        The bullet's flight (default :class:`~shoulderfire.inputs.flight.Flight`: the M855
        bullet, 65 mm sight, 300 m zero, still ICAO air).
    budget : ErrorBudget, optional
        Aim and wind errors per burst, muzzle-velocity sd per shot (default none).
    sights : {"zero", "range"}
        The sights at the zero range, or set for each range (see ``Engagement``).
    dists : mapping or Population, optional
        A population: the shooters' distributions, or a joint
        :class:`~shoulderfire.inputs.population.Population`, as
        :func:`shoulderfire.analyses.montecarlo.run` takes them; with ``n > 1`` and no
        ``dists``, K1, K2, C1 and C2 normal with relative sd 0.1.
    n : int
        Shooters: 1 for the single shooter ``params``.
    seed : optional
        The population's seed (reproducible).
    model, progress, threads, **solve_kw
        As in :func:`shoulderfire.analyses.montecarlo.run` (solver options: ``rtol``, ``method``...).

    Returns
    -------
    RangeCard
    """
    from ..solve.simulation import simulate

    eng = _engagement(target, flight, budget, sights)
    r = check_ranges(ranges)
    n = integer("n", n)
    params = model_params(params, model)
    burst = Burst() if burst is None else burst
    if not isinstance(burst, Burst):
        raise InputTypeError(f"`burst` must be a Burst, got {type(burst).__name__}")
    if n == 1:
        if dists:
            raise InputError("`dists` describes a population: give n > 1 with it")
        res = simulate(params, burst, **solve_kw)
        if not res.success:
            raise InputError(f"the shooter's burst failed to solve: {res.message}")
        va, ha, v0 = res.launch_angles[None], res.launch_angles_h[None], np.array([burst.muzzle_velocity])
        failed, notes = 0, []
    else:
        va, ha, v0, failed = _population(params, burst, dists, n, seed, progress, threads, solve_kw)
        notes = [f"{failed:,} of {n:,} shooters' bursts failed to solve and are left out"] if failed else []
    fired = np.isfinite(va).sum(axis=1)
    if fired.min(initial=burst.rounds) < burst.rounds:  # the operating group stopped some bursts short
        notes.append(f"the bursts fired {fired.mean():.3g} of {burst.rounds} rounds on average (fewest {fired.min()}): "
                     "a round not fired is a miss in P(hit), E[hits] and P(>=1); MPI and ES are over the rounds fired")
    if params.MODEL == "planar":
        notes.append("planar model: the shots have no yaw, so ES is the burst's vertical spread only and MPI h "
                     "the flight's drift; --model spatial gives the horizontal group")
    cols, dist, band = _integrate(eng, va, ha, v0, r, progress and n > 1)
    return RangeCard(columns=cols, distribution=dist, band=band if n > 1 else None, n=n, rounds=burst.rounds,
                     engagement=eng, model=params.MODEL, failed=failed, notes=notes)


def _population(params: Params, burst: Burst, dists: Any, n: int, seed: Any,
                progress: bool, threads: Optional[int], solve_kw: Mapping[str, Any]):
    """The population's launch angles (N, K) and muzzle velocities (N,) from a Monte Carlo."""
    from .montecarlo import run

    dists = dists or {k: {"dist": "normal", "rel_sd": 0.1} for k in ("K1", "K2", "C1", "C2")}
    mc = run(params, burst, dists=dists, n=n, seed=seed, keep="all", outputs=(), progress=progress,
             threads=threads, **solve_kw)
    out = mc.outputs
    assert out is not None and mc.samples is not None
    ok = out["status"] == 0
    va = out["launch_angles"][ok]
    ha = out["launch_angles_h"][ok] if "launch_angles_h" in out else np.zeros_like(va)
    v0 = mc.samples["muzzle_velocity"][ok] if "muzzle_velocity" in mc.samples else \
        np.full(len(va), burst.muzzle_velocity)
    if len(va) == 0:
        raise InputError("no shooter's burst of the population solved")
    return va, ha, v0, int(n - ok.sum())


def _integrate(eng: Engagement, va: np.ndarray, ha: np.ndarray, v0: np.ndarray, ranges: np.ndarray,
               progress: bool):
    """The card's columns (means), distribution and band, over the N shooters in chunks."""
    n, k = va.shape
    sums: Dict[str, np.ndarray] = {}
    dist = np.zeros((len(ranges), k + 1))
    per_shooter = {b: np.empty((len(ranges), n)) for b in BANDED}
    bar = progress_bar(progress, n, "Range card", unit="shooter")
    try:
        for a in range(0, n, _CHUNK):
            b = min(n, a + _CHUNK)
            found = at_range(eng, va[a:b], ha[a:b], v0[a:b], ranges, solved=np.ones(b - a, dtype=bool))
            hits = found.hits
            cols = _card_columns(found)
            for key, val in cols.items():
                sums[key] = sums.get(key, 0.0) + val.sum(axis=1)
            for key in BANDED:
                per_shooter[key][:, a:b] = cols[key]
            dist += np.stack([h.distribution.sum(axis=0) for h in hits])
            bar.update(b - a)
    finally:
        bar.close()
    columns = {"range_m": ranges.copy(), **{key: v / n for key, v in sums.items()}}
    columns = {key: columns[key] for key in COLUMNS}
    band = {key: np.percentile(v, BAND, axis=1).T for key, v in per_shooter.items()}
    return columns, dist / n, band
