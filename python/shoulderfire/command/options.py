"""The one table of the command line's options and the scenario file's keys.

Every option is declared once here: its key (the scenario-file key and the parsed
attribute), its flag, what it is with its unit, its type and default. The parser
(:mod:`shoulderfire.command.cli`) and the scenario-file schema (:mod:`shoulderfire.command.config`)
are both built from this table, so they cannot drift: each command reads the file's
table of its own name (``[montecarlo]`` for ``shoulderfire montecarlo``), and the
shared tables ``[params]``, ``[burst]`` and ``[solver]``.
"""
from __future__ import annotations

import argparse
from dataclasses import dataclass
from typing import Any, Callable, Dict, Optional, Sequence, Tuple

from ..analyses.montecarlo import DEFAULT_OUTPUTS as MC_DEFAULT_OUTPUTS
from ..analyses.optimization import ROBUST_N
from ..inputs.ammunition import CARTRIDGES
from ..inputs.burst import BURST_DEFAULTS, SHAPES
from ..inputs.devices import DEVICES
from ..inputs.flight import SIGHTS
from ..inputs.gas_port import GAS_PORTS, PORT_FIELDS, UPPERS
from ..inputs.mechanism import (
    BUFFERS,
    DEFAULT_PULL_INTERVAL,
    DRIVES,
    FIRE_MODES,
    GAS_SYSTEMS,
    GROUP_DEFAULTS,
    GROUP_DESCRIPTIONS,
    GROUP_FIELDS,
    GROUP_UNITS,
    LOWERS,
)
from ..inputs.params import MODELS, SpatialParams
from ..inputs.path_loads import LOAD_NAMES, LOAD_UNITS
from ..inputs.target import TARGETS
from ..metrics.outputs import ALIASES, OUTPUTS
from ..solve.simulation import DEFAULT_MAX_STEPS, GRAVITY_MODES, METHODS, SOLVER_DEFAULTS


def names_arg(text: str):
    return [n.strip() for n in text.split(",") if n.strip()]


def reals_arg(text: str):
    """"0,0.2,0.45" -> [0.0, 0.2, 0.45]."""
    try:
        values = [float(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected numbers separated by commas, got {text!r}") from None
    if not values:
        raise argparse.ArgumentTypeError(f"expected numbers separated by commas, got {text!r}")
    return values


def bound_arg(text: str):
    """NAME=LOW:HIGH -> (name, (low, high))."""
    name, eq, rng = text.partition("=")
    lo, colon, hi = rng.partition(":")
    try:
        if not (eq and colon):
            raise ValueError
        return name.strip(), (float(lo), float(hi))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected NAME=LOW:HIGH, got {text!r}") from None


def pair_arg(text: str):
    """NAME=VALUE -> (name, value)."""
    name, eq, value = text.partition("=")
    if not eq or not name.strip() or not value.strip():
        raise argparse.ArgumentTypeError(f"expected NAME=VALUE, got {text!r}")
    return name.strip(), value.strip()


def units_arg(text: str):
    """COL=UNIT,... -> {col: unit}."""
    return dict(pair_arg(p) for p in names_arg(text))


def noise_arg(text: str):
    """CH=SD[UNIT],... -> {channel: "SD[UNIT]"} (read to SI by the fit)."""
    return dict(pair_arg(p) for p in names_arg(text))


def t0_arg(text: str):
    """'fit', or one offset (s) per trial, comma-separated."""
    if text.strip() == "fit":
        return "fit"
    try:
        values = [float(v) for v in names_arg(text)]
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected 'fit' or offsets in seconds, comma-separated, got {text!r}") \
            from None
    if not values:
        raise argparse.ArgumentTypeError("expected 'fit' or offsets in seconds")
    return values[0] if len(values) == 1 else values


def dist_arg(text: str):
    """NAME=KIND:key=value,... -> (name, spec)."""
    name, eq, spec = text.partition("=")
    if not eq or not spec:
        raise argparse.ArgumentTypeError(f"expected NAME=KIND:key=value,..., got {text!r}")
    return name.strip(), spec.strip()


def objective_arg(text: str) -> str:
    """A registry output's name (its other spellings, e.g. ``spread``, accepted quietly)."""
    name = ALIASES.get(text, text)
    if name not in OUTPUTS:
        from ..metrics.outputs import unknown_message

        raise argparse.ArgumentTypeError(unknown_message(text))
    return name


def range_arg(text: str) -> float:
    """--range through the API's own range check (finite, > 0, <= 1e6 m)."""
    from ..util.validation import range_m

    try:
        return range_m(float(text))
    except ValueError as exc:  # float() or InputError
        raise argparse.ArgumentTypeError(str(exc)) from None


@dataclass(frozen=True)
class Opt:
    """One option of a command, and the key of the same name in the scenario file.

    ``kind``: ``value`` (one value), ``flag`` (on/off), ``pairs`` (a repeatable
    NAME=... option; a table of the same name in the file, merged with the options
    given), ``positional``.
    """

    key: str
    help: str
    type: Callable[[str], Any] = float
    default: Any = None
    kind: str = "value"
    choices: Optional[Sequence[str]] = None
    flag: Optional[str] = None
    metavar: Optional[str] = None
    in_file: bool = True
    #: The parsed attribute, where the file key alone would clash (the target's `shape`).
    dest: Optional[str] = None
    #: The key of another option of the command without which this one does nothing.
    requires: Optional[str] = None

    @property
    def flags(self) -> Tuple[str, ...]:
        return (self.flag or "--" + self.key.replace("_", "-"),)

    @property
    def attr(self) -> str:
        """The attribute of the parsed arguments that holds this option."""
        return self.dest or self.key

    def add_to(self, parser: argparse._ActionsContainer) -> None:
        default_text = "" if self.default is None else f" (default {self.default})"
        if self.kind == "positional":
            parser.add_argument(self.attr, nargs="?", metavar=self.metavar, help=self.help + default_text)
        elif self.kind == "positionals":
            parser.add_argument(self.attr, nargs="*", metavar=self.metavar, help=self.help)
        elif self.kind == "flag":
            parser.add_argument(*self.flags, dest=self.attr, action="store_true", default=None, help=self.help)
        elif self.kind == "pairs":
            parser.add_argument(*self.flags, dest=self.attr, type=self.type, action="append", metavar=self.metavar,
                                help=self.help + " (repeatable)")
        else:
            parser.add_argument(*self.flags, dest=self.attr, type=self.type, choices=self.choices,
                                metavar=self.metavar, help=self.help + default_text)


# ------------------------------------------------------------------ shared tables

#: [burst]: the shots (the file may also give `table = { t = [...], force = [...] }`).
#: The port drive's numeric fields that a file or an option may give, and what they are.
_PORT_HELP = {
    "port_distance": "the gas port's distance from the bolt face (m; default the gas system's)",
    "tube_length": "the gas tube's length (m; default the gas system's)",
    "gas_speed": "the speed the pressure runs down the tube and empties the barrel (m/s)",
    "V_0": "the carrier's gas chamber's volume in battery (m^3)",
    "A_k": "the carrier's area under the chamber's pressure (m^2)",
    "gamma": "the propellant gas's ratio of heats",
    "kappa": "the port's inflow constant (m^3/s; fitted once, docs/mechanism.md)",
    "tau_leak": "the chamber's leak time constant (s)",
    "tau_vent": "the chamber's vent time constant (s)",
    "s_vent": "the carrier's travel past which the chamber vents (m)",
}
_PORT_FLOATS = tuple(n for n in PORT_FIELDS if n in _PORT_HELP)
_LOAD_HELP = {"F_h": "hammer cocking force, rearward", "s_h0": "the hammer's window from", "s_h1": "the hammer's "
              "window to", "F_st": "stripping and chambering force, forward", "s_lock": "the stripping window "
              "from (to s_feed)", "F_cam": "the cam's lock-up force, forward", "s_u": "the cam's window from battery "
              "to", "F_fr": "Coulomb friction, both ways",
              "m_bolt": "the bolt's mass, picked up at s_u (cam dwell; 0 none)"}

BURST = (
    Opt("rounds", "number of shots", int, BURST_DEFAULTS["rounds"]),
    Opt("rate_rpm", "cyclic rate (rounds/min)", float, BURST_DEFAULTS["rate_rpm"]),
    Opt("impulse", "recoil impulse per shot J (N s)", float, BURST_DEFAULTS["impulse"]),
    Opt("duration", "pulse duration tau (s)", float, BURST_DEFAULTS["duration"]),
    Opt("shape", "pulse shape (a tabulated curve through the scenario file's burst.table)", str,
        BURST_DEFAULTS["shape"], choices=tuple(s for s in SHAPES if s != "tabulated")),
    Opt("barrel_time", "time from shot start to muzzle exit (s)", float, BURST_DEFAULTS["barrel_time"]),
    Opt("muzzle_velocity", "the bullets' muzzle velocity v0 relative to the weapon (m/s), for their launch "
        "direction", float, BURST_DEFAULTS["muzzle_velocity"], flag="--v0", dest="v0"),
    Opt("bore_impulse", "bore-exp only: the in-bore part of the impulse (N s), the rest the jet's (a cartridge "
        "burst sets it)", float),
    Opt("device", "a muzzle device preset on the gas jet (its values and sources in docs/devices.md); "
        "--eta, --kappa-v, --kappa-h override it", str, "bare", choices=tuple(DEVICES)),
    Opt("eta", "muzzle device: axial efficiency on the jet, 0 bare to 2", float, BURST_DEFAULTS["eta"]),
    Opt("kappa_v", "muzzle device: fraction of the jet thrown up (pushes the muzzle down), -1 to 1", float,
        BURST_DEFAULTS["kappa_v"]),
    Opt("kappa_h", "muzzle device: fraction of the jet thrown to the shooter's right (pushes the muzzle left), "
        "-1 to 1", float, BURST_DEFAULTS["kappa_h"]),
    # The operating group (docs/mechanism.md): off (mode fixed) unless asked for.
    Opt("mode", "how the shots are timed: fixed (at --rate-rpm), or by the operating group, automatic (the next "
        "shot t_lock after the carrier returns) or semi (one per trigger pull)", str, "fixed", choices=FIRE_MODES),
    Opt("buffer", "operating group: a buffer preset (carrier group plus buffer mass m_c; docs/mechanism.md)", str,
        choices=tuple(BUFFERS)),
    Opt("gas", "operating group: the gas system: with the impulse drive a preset of J_c, t_port (carbine, "
        "rifle); with the port drive the port's place and the tube (pistol, carbine, mid-length, rifle)", str,
        choices=tuple(dict.fromkeys([*GAS_SYSTEMS, *GAS_PORTS]))),
    # Round two (docs/mechanism.md): the port drive, from the gun's geometry.
    Opt("drive", "operating group: what drives the carrier: impulse (J_c, round one) or port (the upper's gas "
        "through its chamber; set by --lower, --upper, or --barrel-length with --gas)", str, choices=DRIVES),
    Opt("lower", "port drive: a lower preset (buffer mass, spring, stroke, loads along the path)", str,
        choices=tuple(LOWERS)),
    Opt("upper", "port drive: an upper preset (barrel length and gas system)", str, choices=tuple(UPPERS)),
    Opt("suppressor", "port drive: a suppressor on the muzzle (a longer blowdown)", kind="flag"),
    Opt("port_cartridge", "port drive: the cartridge of its interior ballistics (default: --cartridge if it has "
        "them, else M193)", str),
    *(Opt(name, f"port drive: {_PORT_HELP[name]}", float) for name in _PORT_FLOATS),
    *(Opt(name, f"loads along the path: {_LOAD_HELP[name]} ({LOAD_UNITS[name]})", float) for name in LOAD_NAMES),
    Opt("one_sided_pad", "the shoulder as a pad that cannot pull (cycling solves; docs/mechanism.md)", kind="flag"),
    Opt("K_g", "the hands' grip beside the pad: stiffness (N/m)", float),
    Opt("C_g", "the hands' grip beside the pad: damping (N s/m)", float),
    Opt("pull_interval", "semi: time between trigger pulls (s)", float, DEFAULT_PULL_INTERVAL),
    Opt("pulls", "semi: the trigger pulls themselves (s), comma-separated from 0, e.g. 0,0.21,0.5 (a recorded "
        "trigger trace, instead of --pull-interval)", reals_arg),
    *(Opt(name, f"operating group: {GROUP_DESCRIPTIONS[name]} ({GROUP_UNITS[name]})", float, GROUP_DEFAULTS[name],
          flag="--" + name.lower().replace("_", "-"), dest="group_" + name) for name in GROUP_FIELDS),
)
#: The [burst] keys of the operating group.
GROUP_KEYS = ("mode", "buffer", "gas", "pull_interval", "pulls", *GROUP_FIELDS, "drive", "lower", "upper",
              "suppressor", "port_cartridge", *_PORT_FLOATS, *LOAD_NAMES, "one_sided_pad", "K_g", "C_g")
#: The [burst] keys that ask for the port drive (so does [ammunition] barrel_length with gas).
PORT_DRIVE_KEYS = ("lower", "upper", "suppressor", "port_cartridge", *_PORT_FLOATS)
#: [solver]
SOLVER = (
    Opt("t_end", "end of the simulation (s); default rounds x 60 / rate_rpm, one shot period past the last "
        "shot's start (0.3 s for the paper's burst); with --mode automatic or semi honoured when given, by default "
        "the end of one burst once it is decided", float),
    Opt("rtol", "relative tolerance of the error control", float, SOLVER_DEFAULTS["rtol"]),
    Opt("atol", "absolute tolerance of the error control", float, SOLVER_DEFAULTS["atol"]),
    Opt("gravity", "gravity mode", str, SOLVER_DEFAULTS["gravity"], choices=GRAVITY_MODES),
    Opt("max_steps", "limit on solver steps per trajectory", int, DEFAULT_MAX_STEPS),
    Opt("method", "integrator: Dormand-Prince 5(4) or the 8th-order DOP853 (fewer steps at tight rtol)", str,
        SOLVER_DEFAULTS["method"], choices=METHODS),
)


def solver_options(command: str) -> Tuple[Opt, ...]:
    """The [solver] options as ``command`` offers them: a fit solves at its own tolerances
    (:data:`~shoulderfire.analyses.fit_problem.FIT_SOLVER`), and its help says so."""
    if command != "calibrate":
        return SOLVER
    from dataclasses import replace

    from ..analyses.fit_problem import FIT_SOLVER

    return tuple(replace(o, default=FIT_SOLVER[o.key], help=o.help + ", the fit's own (a simulation's is "
                         f"{o.default})") if o.key in FIT_SOLVER else o for o in SOLVER)


#: [solver] too, for the commands that solve batches.
THREADS = Opt("threads", "worker threads, 1 to 4 per CPU (default: all cores)", int)

#: [ammunition]: shots from a cartridge or a pressure curve instead of impulse and barrel time.
AMMUNITION = (
    Opt("cartridge", "a named cartridge (its sources in shoulderfire.inputs.ammunition)", str,
        choices=tuple(CARTRIDGES)),
    Opt("bullet_mass_g", "bullet mass (g)", float),
    Opt("muzzle_velocity", "muzzle velocity (m/s): a cartridge's, or alone the bullets' launch speed "
        f"(default {BURST_DEFAULTS['muzzle_velocity']:g})", float),
    Opt("charge_mass_g", "propellant charge mass (g)", float),
    Opt("barrel_length", "barrel length (m); with the port drive (or with --gas and --mode automatic or semi) "
        "the upper's barrel, from the bolt face", float),
    Opt("gas_velocity_factor", "powder gas velocity / muzzle velocity (default 1.75)", float),
    Opt("pressure", "breech-pressure curve, CSV with 't (ms), pressure (MPa)' columns", str, metavar="FILE.csv"),
    Opt("bore_diameter", "bore diameter for --pressure (mm)", float),
)

#: [target]: a target at the range, for the hit probabilities (any of these makes one).
TARGET = (
    Opt("width", "target width (m); default 0.5", float, flag="--target-width", dest="target_width"),
    Opt("height", "target height (m); default 1.0", float, flag="--target-height", dest="target_height"),
    Opt("shape", "target shape; default rectangle", str, flag="--target-shape", choices=("rectangle", "ellipse"),
        dest="target_shape"),
    Opt("center_h", "target centre right of the aim point (m); default 0", float, flag="--target-h",
        dest="target_h"),
    Opt("center_v", "target centre above the aim point (m); default 0", float, flag="--target-v",
        dest="target_v"),
    Opt("dispersion_mrad", "weapon and ammunition dispersion, sd of a circular normal per shot (mrad); "
        "default 0", float, flag="--dispersion", dest="dispersion"),
    Opt("name", "a named target (a stepped silhouette; its outline in shoulderfire.inputs.target.SILHOUETTES)", str,
        flag="--target", choices=tuple(TARGETS), dest="target_name"),
)

#: [flight]: the bullet's flight to the target (needs the ballistics extra).
FLIGHT = (
    Opt("bullet", "the bullet: a named cartridge's ballistic data (drag table and BC); default 5.56x45-M855",
        str, choices=tuple(k for k, c in CARTRIDGES.items() if c.bullet is not None)),
    Opt("sight_height", "sight line over the bore (m); default 0.065", float),
    Opt("zero_range", "range where the nominal shot crosses the point of aim (m); default 300", float),
    Opt("crosswind", "mean crosswind (m/s, + from the shooter's left: drifts right); default 0", float),
    Opt("temperature", "air temperature (deg C); default 15", float),
    Opt("altitude", "range altitude above sea level (m); default 0", float),
    Opt("sights", "'zero': sights stay at the zero (battle-sight zero); 'range': set for each range and the "
        "mean wind; default zero", str, choices=SIGHTS),
)
#: [budget]: the errors of a burst at range.
BUDGET = (
    Opt("aim_sd_mrad", "aim error per burst, sd per axis (mrad); default 0", float, flag="--aim-sd"),
    Opt("wind_sd", "crosswind error per burst, sd (m/s); default 0", float),
    Opt("muzzle_velocity_sd", "muzzle-velocity sd shot to shot (m/s); default 0", float),
)

# ------------------------------------------------------------------ command tables

_RANGE = Opt("range_m", "target range (m)", range_arg, 100.0, flag="--range")
_SEED = Opt("seed", "random seed (default: fresh entropy, printed)", int)
_NAMES = Opt("names", "fields to vary, comma-separated", names_arg, "K1,K2,C1,C2")
_OBJECTIVE = Opt("objective", "the registry output to study (shoulderfire.OUTPUTS), e.g. theta_end, burst_spread, "
                 "peak_shoulder_force, hit_expected", objective_arg, "theta_end", metavar="OUTPUT")
_SPAN = Opt("span", "relative half-width of each range: base x (1 -+ span)", float, 0.5)
_BOUNDS = Opt("bounds", "absolute range of a varied field", bound_arg, kind="pairs", flag="--bound",
              metavar="NAME=LOW:HIGH")
_POPULATION = Opt("population", "draw the shooters from a population file (shoulderfire population --out, or "
                  "Population.save): a joint distribution with its correlations, instead of --dist", str,
                  metavar="FILE.json")
_GLOBAL_POPULATION = Opt("population", "the inputs' distributions from a population file instead of uniform ranges "
                         "(independent marginals only: the indices assume independent inputs)", str,
                         metavar="FILE.json")

#: Each command: its help line and its own options (its table in the scenario file).
COMMANDS: Dict[str, Tuple[str, Tuple[Opt, ...]]] = {
    "simulate": ("simulate one burst and print a summary table", (
        _RANGE, Opt("aim_sd_mrad", "aim error shared by the burst's shots, sd per axis (mrad), for the hit "
                    "probabilities on the target: it lowers P(at least one hit) (needs a target)", float, 0.0,
                    flag="--aim-sd"),
        Opt("track", "draw the burst's climb and drift on the target face", str, metavar="FILE.png",
            in_file=False),
        Opt("history", "write the time history as CSV: t, the states, recoil, pitch (yaw) and the shoulder "
            "force at --history-points times over [0, t_end] (SI, units in the column names)", str,
            metavar="FILE.csv", in_file=False),
        Opt("history_points", "points of the time history", int, 2001, requires="history"))),
    "sensitivity": ("one-at-a-time sensitivity (the paper's Figure 5)", (
        _RANGE, _NAMES, _SPAN, Opt("points", "points per sweep", int, 21), _OBJECTIVE)),
    "montecarlo": ("Monte Carlo dispersion over a shooter population", (
        _RANGE, _SEED, Opt("n", "number of shooters", int, 10_000),
        Opt("dists", "a varied field and its distribution, e.g. K1=normal:rel_sd=0.1, C2=lognormal:rel_sd=0.2, "
                     "impulse=uniform:rel=0.05 (default K1, K2, C1, C2 normal with rel_sd 0.1)", dist_arg,
            kind="pairs", flag="--dist", metavar="NAME=SPEC"),
        _POPULATION,
        Opt("chunk", "trajectories per batch", int, 65536),
        Opt("keep", "keep every sample ('all') or only the summary", str, "summary", choices=("summary", "all")),
        Opt("outputs", "registry outputs to summarise (mean, sd, percentiles), comma-separated", names_arg,
            ",".join(MC_DEFAULT_OUTPUTS)),
        Opt("parquet", "stream every shooter's draws and outputs to a Parquet file (needs pyarrow), memory "
            "bounded by --chunk however large --n", str, metavar="FILE.parquet", in_file=False),
        Opt("no_progress", "no progress bar (the same as --quiet)", str, False, kind="flag", in_file=False))),
    "sobol": ("Sobol' global sensitivity indices (SALib)", (
        _RANGE, _SEED, _NAMES, _SPAN, _BOUNDS, _OBJECTIVE, _GLOBAL_POPULATION,
        Opt("n", "base sample size, a power of 2", int, 1024),
        Opt("second_order", "also second-order indices", str, False, kind="flag"))),
    "morris": ("Morris elementary-effects screening (SALib)", (
        _RANGE, _SEED, _NAMES, _SPAN, _BOUNDS, _OBJECTIVE, _GLOBAL_POPULATION,
        Opt("trajectories", "Morris trajectories", int, 100),
        Opt("levels", "grid levels, even", int, 4))),
    "calibrate": ("calibrate parameters to measured recoil/velocity/pitch/yaw (CSV); also `fit`", (
        Opt("data", "measured series; the header names columns and units, e.g. 't (ms),recoil (mm)'; several "
            "files are trials of one shooter, fitted jointly (shared fields, an offset each)", str,
            kind="positionals", metavar="DATA.csv"),
        Opt("fit", "fields to fit, comma-separated", names_arg, "K1,C1,K2,C2"),
        Opt("profile", "fitted fields to give a profile-likelihood 95 % interval, comma-separated (default: tau_c "
            "when it is fitted; 'none' for none): a Wald interval more than 30 % off its profile is flagged",
            names_arg, metavar="NAME,..."),
        Opt("noise", "the sensors' noise sd per channel, with its unit, e.g. recoil=0.2mm,pitch=0.1mrad: the "
            "residuals' weights, the standard errors and the chi-square test use it", noise_arg,
            metavar="CH=SD[UNIT],..."),
        Opt("t0", "the trigger offset (s): 'fit' (default) or the known offset, one per trial comma-separated",
            t0_arg, "fit", metavar="fit|S[,S...]"),
        Opt("compare", "also fit the passive shooter (the aim control's gains at 0) and compare the two models "
            "(likelihood ratio, AIC, BIC)", str, False, kind="flag"),
        Opt("units", "units of the data columns whose header gives none, e.g. t=ms,recoil=mm (a header without "
            "units is refused otherwise)", units_arg, metavar="COL=UNIT,..."),
        Opt("bounds", "bounds of a fitted field", bound_arg, kind="pairs", flag="--bound",
            metavar="NAME=LOW:HIGH"))),
    "optimize": ("minimise muzzle climb, spread or recoil (or maximise hits) over parameters", (
        _RANGE, _SEED,
        Opt("vary", "a design variable and its bounds", bound_arg, kind="pairs", metavar="NAME=LOW:HIGH"),
        Opt("objective", "the registry output to optimise: minimised (signed ones in magnitude), hit "
            "probabilities maximised", objective_arg, "theta_end", metavar="OUTPUT"),
        Opt("robust", "a shooter-population distribution: minimise over the population", dist_arg,
            kind="pairs", metavar="NAME=SPEC"),
        Opt("robust_n", "population size per candidate (with --robust)", int, ROBUST_N, requires="robust"),
        Opt("robust_stat", "population statistic: mean or pNN, e.g. p95 (with --robust)", str, "mean",
            requires="robust"),
        Opt("maxiter", "generations of differential evolution", int, 100))),
    "paper": ("rerun the paper's study and compare with its numbers", (
        Opt("outdir", "where figure3.png and figure5.png go", str, "."),
        Opt("no_figures", "only print the table", str, False, kind="flag"))),
    "compare": ("compare two or more scenario files (or result files) output by output, against the first", (
        Opt("scenarios", "scenario files (TOML) or result files (--json); the first is the baseline; the options "
            "given here apply to every one", str, kind="positionals", metavar="SCENARIO", in_file=False,
            dest="scenarios_files"),
        _RANGE, _SEED,
        Opt("outputs", "registry outputs to compare, comma-separated (default: climb_last, theta_end, "
            "burst_spread, the loads, and the group and hit outputs that apply)", names_arg),
        Opt("n", "shooters per case: more than 1 compares populations on common random numbers, with "
            "confidence intervals of the difference", int, 1),
        Opt("dists", "a varied field of the population and its distribution, as in montecarlo (default K1, K2, "
            "C1, C2 normal with rel_sd 0.1)", dist_arg, kind="pairs", flag="--dist", metavar="NAME=SPEC"),
        _POPULATION,
        Opt("confidence", "confidence level of the intervals", float, 0.95))),
    "outputs": ("list every output: its name, unit and meaning (for --objective, --outputs)", ()),
    "population": ("build a shooter population from fitted shooters (calibrate --json files): mean and covariance "
                   "in log space, each fit's own noise removed, with a bootstrap over the shooters", (
        Opt("fits", "the fits, one per shooter (calibrate --json result files)", str, kind="positionals",
            metavar="FIT.json"),
        Opt("names", "the fields of the population (default: those every fit fitted)", names_arg),
        Opt("bootstrap", "replicates of the population's uncertainty: bootstrap resamples over the shooters, or "
            "posterior draws with --method bayes (0: none)", int, 200),
        Opt("method", "the population's uncertainty: a bootstrap over the shooters, or the posterior of the "
            "hierarchical normal model by emcee (needs the bayes extra)", str, "bootstrap",
            choices=("bootstrap", "bayes")),
        Opt("seed", "seed of the bootstrap", int, 0),
        Opt("accept_flagged", "admit a fit that its file flags (did not converge, misfit, systematic residuals, on a "
            "bound, unidentifiable, or another model or fields than the others), named by its path, file name or "
            "stem; the population records it and why (a flagged fit is refused otherwise)", names_arg,
            kind="pairs", metavar="NAME[,NAME...]"),
        Opt("out", "write the population to this file (JSON; montecarlo --population reads it)", str,
            metavar="FILE.json", in_file=False))),
    "explore": ("the interactive explorer: a local web page of sliders and live views (needs the explore extra)", (
        Opt("port", "port to listen on (default: a free one)", int, 0, in_file=False),
        Opt("host", "address to listen on; anything but 127.0.0.1 lets other machines in (a warning says so)", str,
            "127.0.0.1", in_file=False),
        Opt("no_browser", "do not open the browser", str, False, kind="flag", in_file=False))),
    "range-card": ("P(hit) against range for one shooter or a population: the bullet's flight, aim and wind "
                   "errors (needs the ballistics extra)", (
        Opt("ranges", "ranges (m): START:STOP:STEP or a comma list", str, "25:600:25"),
        _SEED, Opt("n", "shooters: 1 for the one shooter given, more for a population", int, 1),
        Opt("dists", "a varied field of the population and its distribution, as in montecarlo (default K1, K2, "
            "C1, C2 normal with rel_sd 0.1)", dist_arg, kind="pairs", flag="--dist", metavar="NAME=SPEC"),
        _POPULATION)),
    "band": ("a population's mean, sd or percentile of an output, with the band its own uncertainty gives (its "
             "bootstrap replicates or posterior draws: a population file from shoulderfire population)", (
        _POPULATION, _RANGE, _SEED,
        Opt("output", "the registry output (shoulderfire.OUTPUTS)", objective_arg, "climb_last", metavar="OUTPUT"),
        Opt("stat", "the population statistic: mean, sd or pNN (a percentile, e.g. p95)", str, "mean"),
        Opt("level", "the band's probability", float, 0.9),
        Opt("pool", "shooters solved once for every replicate, each weighted by its density (0: each replicate "
            "solves its own --n)", int, 4096),
        Opt("n", "shooters per replicate solved on its own (one without a density, or under --pool 0)", int,
            256))),
}


#: What each command offers besides its own options: a target for the hit probabilities,
#: --threads (it solves batches), --scheduler/--workers (it runs on an executor), --model.
#: Other names a command answers to (the command line's; the scenario file's table is the
#: command's own name): `fit` for `calibrate`.
COMMAND_ALIASES: Dict[str, Tuple[str, ...]] = {"calibrate": ("fit",)}
FEATURES: Dict[str, Tuple[str, ...]] = {
    "simulate": ("target", "model"),
    "sensitivity": ("target", "threads", "distributed", "model"),
    "montecarlo": ("target", "threads", "distributed", "model"),
    "sobol": ("target", "threads", "distributed", "model"),
    "morris": ("target", "threads", "distributed", "model"),
    "calibrate": ("threads", "model"),
    "optimize": ("target", "threads", "model"),
    "paper": ("threads",),
    "compare": ("target", "threads", "model"),
    "outputs": ("bare",),
    "population": ("bare", "replay"),
    "range-card": ("target", "range", "threads", "model"),
    "band": ("target", "threads", "model"),
    "explore": ("server",),
}
for _command in ("sensitivity", "montecarlo", "sobol", "morris", "optimize"):
    FEATURES[_command] += ("range",)  # hits at range as objectives

#: The models the command line offers (``--model``, ``params.model`` in a file).
MODEL_NAMES = tuple(MODELS)


def file_schema() -> Dict[str, Tuple[str, ...]]:
    """The scenario file's tables and keys, from the tables above."""
    schema: Dict[str, Tuple[str, ...]] = {
        "params": tuple(SpatialParams.FIELDS) + ("per_degree", "model", "control"),
        "burst": tuple(o.key for o in BURST) + ("table", "barrel_length"),
        "solver": tuple(o.key for o in SOLVER) + (THREADS.key,),
        "target": tuple(o.key for o in TARGET) + ("parts",),
        "ammunition": tuple(o.key for o in AMMUNITION),
        "flight": tuple(o.key for o in FLIGHT),
        "budget": tuple(o.key for o in BUDGET),
    }
    for command, (_, opts) in COMMANDS.items():
        schema[command] = tuple(o.key for o in opts if o.in_file)
    return schema
