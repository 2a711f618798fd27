"""Type stub of the Rust extension (hand-written; checked with mypy.stubtest)."""
from typing import Any, Dict, List, Optional, Tuple, TypedDict, final

import numpy as np
import numpy.typing as npt

from .errors import InputError as InputError

__all__ = [
    "CoreBurst", "SolverOptions", "InputError", "MAX_THREADS", "__version__", "N_BURST_COLS", "PARAM_NAMES",
    "GRAVITY_MODES",
    "METHODS", "SHAPES", "MODELS", "SOLVER_DEFAULTS", "PARAM_DEFAULTS", "simulate_batch",
    "simulate_one", "param_names", "rhs", "status_messages", "validate_params", "_panic_for_tests",
]

PARAM_NAMES: List[str]
N_BURST_COLS: int
MAX_THREADS: int
#: The one list of each choice, and the defaults, written in Rust.
GRAVITY_MODES: List[str]
METHODS: List[str]
SHAPES: List[str]
MODELS: List[str]
SOLVER_DEFAULTS: Dict[str, Any]
PARAM_DEFAULTS: Dict[str, float]
__version__: str

_F64 = npt.NDArray[np.float64]
_U64 = npt.NDArray[np.uint64]

class _Summaries(TypedDict):
    """Per-row summary columns (length N, or 1 for a single solve)."""

    theta_end: _F64  # rad
    peak_recoil: _F64  # m
    peak_pitch: _F64  # rad
    peak_shoulder_force: _F64  # N
    shoulder_force_time: _F64  # s
    shoulder_impulse: _F64  # N s
    dissipated_recoil: _F64  # J
    dissipated_pitch: _F64  # J
    energy_stored: _F64  # J
    t_reached: _F64  # s
    y_end: _F64  # (N, n_state): planar m, rad, m/s, rad/s; spatial m, rad, rad, m/s, rad/s, rad/s
    nfev: _U64
    nsteps: _U64
    nrejected: _U64
    status: npt.NDArray[np.int8]
    shot_angles: _F64  # (N, rounds) rad, vertical; (rounds,) for a single solve

class _Spatial(TypedDict, total=False):
    """Outputs of the spatial model only."""

    psi_end: _F64  # rad
    peak_yaw: _F64  # rad, signed
    shot_angles_h: _F64  # like shot_angles, horizontal (rad, positive to the right)
    dissipated_yaw: _F64  # J

class _BatchOutputs(_Summaries, _Spatial, total=False):
    samples: _F64  # (N, len(t_eval), n_state), only with t_eval

class _OneOutputs(_Summaries, _Spatial, total=False):
    t: _F64  # (n,) s
    y: _F64  # (n, n_state)
    message: str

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
    ) -> "CoreBurst": ...
    def breakpoints(self, t_end: float) -> npt.NDArray[np.float64]: ...
    def force(self, t: npt.NDArray[np.float64], t_end: float) -> npt.NDArray[np.float64]: ...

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
) -> _BatchOutputs: ...
def simulate_one(
    params: npt.NDArray[np.float64],
    burst: CoreBurst,
    options: SolverOptions,
    t_eval: Optional[npt.NDArray[np.float64]] = None,
    model: str = "planar",
) -> _OneOutputs: ...
def validate_params(row: npt.NDArray[np.float64], model: str = "planar") -> None: ...
def param_names(model: str) -> List[str]: ...
def rhs(
    row: npt.NDArray[np.float64],
    force: float,
    y: npt.NDArray[np.float64],
    gravity: str = "compensated",
    model: str = "planar",
) -> npt.NDArray[np.float64]: ...
def status_messages() -> List[Tuple[int, str]]: ...
def _panic_for_tests(in_parallel: bool) -> None: ...
