"""Type stub of the Rust extension (hand-written; checked with mypy.stubtest)."""
from typing import Any, Dict, List, Optional, Tuple, final

import numpy as np
import numpy.typing as npt

from .util.errors import InputError as InputError

__all__ = [
    "CoreBurst", "SolverOptions", "InputError", "MAX_THREADS", "__version__", "N_BURST_COLS", "PARAM_NAMES",
    "GRAVITY_MODES",
    "METHODS", "SHAPES", "MODELS", "SOLVER_DEFAULTS", "PARAM_DEFAULTS", "BURST_DEFAULTS", "RESULTS", "simulate_batch",
    "simulate_one", "param_names", "rhs", "hit_distribution", "shot_probabilities", "status_codes", "t_end_after",
    "shoulder_force",
    "validate_params", "FIRE_MODES", "OUTCOMES", "CARRIER_NAMES", "CARRIER_DEFAULTS", "simulate_cycle", "carrier_rhs",
    "PORT_NAMES", "N_PORT", "LOAD_NAMES", "PAD_NAMES", "le_duc_constants", "bore_ballistics", "FLIGHT_TERMS",
    "flight_impacts", "NEGLIGIBLE_PAIR_WEIGHT",
]

PARAM_NAMES: List[str]
N_BURST_COLS: int
MAX_THREADS: int
#: The one list of each choice, and the defaults, written in Rust.
GRAVITY_MODES: List[str]
METHODS: List[str]
SHAPES: List[str]
MODELS: List[str]
#: The flight table's terms that `flight_impacts` reads, in its order.
FLIGHT_TERMS: List[str]
#: The hit kernel's default cut: it skips node pairs of a smaller weight.
NEGLIGIBLE_PAIR_WEIGHT: float
SOLVER_DEFAULTS: Dict[str, Any]
PARAM_DEFAULTS: Dict[str, float]
BURST_DEFAULTS: Dict[str, Any]
#: The operating group: fire modes, outcomes, field names and defaults.
FIRE_MODES: List[str]
OUTCOMES: List[str]
CARRIER_NAMES: List[str]
CARRIER_DEFAULTS: Dict[str, float]
#: The port drive's row and the loads' row, in the core's column order.
PORT_NAMES: List[str]
N_PORT: int
LOAD_NAMES: List[str]
PAD_NAMES: List[str]
#: The result schema: (name, SI unit, meaning, yaw-only, kind) per output column.
RESULTS: List[Tuple[str, str, str, bool, str]]
__version__: str

_F64 = npt.NDArray[np.float64]
_U64 = npt.NDArray[np.uint64]

#: A solve's result dict: the columns the schema (RESULTS) names for the model, keyed by
#: name, plus ``samples`` (batch, with t_eval) or ``t``, ``y`` and ``message`` (one solve).
_Outputs = Dict[str, Any]

@final
class CoreBurst:
    def __new__(
        cls,
        shape: str,
        rounds: int,
        impulse: float,
        duration: float,
        rate_rpm: float,
        barrel_time: float,
        table_t: Optional[npt.NDArray[np.float64]] = None,
        table_f: Optional[npt.NDArray[np.float64]] = None,
        *,
        muzzle_velocity: Optional[float] = None,
        eta: float = 0.0,
        kappa_v: float = 0.0,
        kappa_h: float = 0.0,
        bore_impulse: Optional[float] = None,
    ) -> "CoreBurst": ...
    def breakpoints(self, t_end: float) -> npt.NDArray[np.float64]: ...
    def force(self, t: npt.NDArray[np.float64], t_end: float) -> npt.NDArray[np.float64]: ...
    @property
    def period(self) -> float: ...
    def shot_times(self, exit: bool = False) -> npt.NDArray[np.float64]: ...

@final
class SolverOptions:
    def __new__(
        cls, *, t_end: float, rtol: float, atol: float, max_steps: int, gravity: str, method: str
    ) -> "SolverOptions": ...
    @property
    def t_end(self) -> float: ...

def simulate_batch(
    params: npt.NDArray[np.float64],
    burst: CoreBurst,
    burst_rows: Optional[npt.NDArray[np.float64]],
    options: SolverOptions,
    t_eval: Optional[npt.NDArray[np.float64]] = None,
    threads: Optional[int] = None,
    row_offset: int = 0,
    model: str = "planar",
) -> _Outputs: ...
def simulate_cycle(
    params: npt.NDArray[np.float64],
    carrier: npt.NDArray[np.float64],
    burst: CoreBurst,
    burst_rows: Optional[npt.NDArray[np.float64]],
    options: SolverOptions,
    mode: str,
    pulls: Optional[npt.NDArray[np.float64]] = None,
    t_eval: Optional[npt.NDArray[np.float64]] = None,
    threads: Optional[int] = None,
    row_offset: int = 0,
    model: str = "planar",
    early_end: bool = False,
    port: Optional[npt.NDArray[np.float64]] = None,
    loads: Optional[npt.NDArray[np.float64]] = None,
    pad: Optional[npt.NDArray[np.float64]] = None,
) -> _Outputs: ...
def le_duc_constants(m_b: float, area: float, v: float, travel: float, p_max: float,
                     t_b: float) -> Tuple[float, float, float]: ...
def bore_ballistics(row: npt.NDArray[np.float64], u: npt.NDArray[np.float64],
                    tau: Optional[npt.NDArray[np.float64]] = None) -> Dict[str, Any]: ...
def carrier_rhs(
    row: npt.NDArray[np.float64],
    carrier: npt.NDArray[np.float64],
    y: npt.NDArray[np.float64],
    force: float = 0.0,
    f_c: float = 0.0,
    f_b: float = 0.0,
    gravity: str = "compensated",
    model: str = "planar",
) -> npt.NDArray[np.float64]: ...
def simulate_one(
    params: npt.NDArray[np.float64],
    burst: CoreBurst,
    options: SolverOptions,
    t_eval: Optional[npt.NDArray[np.float64]] = None,
    model: str = "planar",
) -> _Outputs: ...
def validate_params(row: npt.NDArray[np.float64], model: str = "planar") -> None: ...
def param_names(model: str) -> List[str]: ...
def rhs(
    row: npt.NDArray[np.float64],
    force: float,
    y: npt.NDArray[np.float64],
    gravity: str = "compensated",
    model: str = "planar",
    normal_v: float = 0.0,
    normal_h: float = 0.0,
    aim_pitch: float = 0.0,
    aim_yaw: float = 0.0,
) -> npt.NDArray[np.float64]: ...
def flight_impacts(
    terms: List[npt.NDArray[np.float64]],
    v_angles: npt.NDArray[np.float64],
    h_angles: npt.NDArray[np.float64],
    dv0: Optional[npt.NDArray[np.float64]] = None,
    dwind: Optional[npt.NDArray[np.float64]] = None,
    range_major: bool = False,
    from_nominal: bool = False,
    threads: Optional[int] = None,
) -> npt.NDArray[np.float64]: ...
def hit_distribution(
    means: npt.NDArray[np.float64],
    shot_sd: npt.NDArray[np.float64],
    nodes_h: npt.NDArray[np.float64],
    weights_h: npt.NDArray[np.float64],
    nodes_v: npt.NDArray[np.float64],
    weights_v: npt.NDArray[np.float64],
    rects: npt.NDArray[np.float64],
    min_pair_weight: float = ...,
    threads: Optional[int] = None,
) -> npt.NDArray[np.float64]: ...
def shot_probabilities(
    points: npt.NDArray[np.float64],
    sd: npt.NDArray[np.float64],
    rects: npt.NDArray[np.float64],
    threads: Optional[int] = None,
) -> npt.NDArray[np.float64]: ...
def group_columns(points: npt.NDArray[np.float64], threads: Optional[int] = None) -> npt.NDArray[np.float64]: ...
def status_codes() -> List[Tuple[int, str, str]]: ...
def t_end_after(rounds: int, rate_rpm: float) -> float: ...
def shoulder_force(
    k1: npt.NDArray[np.float64],
    c1: npt.NDArray[np.float64],
    x0: npt.NDArray[np.float64],
    x: npt.NDArray[np.float64],
    xdot: npt.NDArray[np.float64],
) -> npt.NDArray[np.float64]: ...
