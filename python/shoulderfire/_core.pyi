"""Type stub of the Rust extension (hand-written; checked with mypy.stubtest)."""
from typing import Any, Dict, List, Optional, Tuple, final

import numpy as np
import numpy.typing as npt

from .errors import InputError as InputError

__all__ = [
    "CoreBurst", "InputError", "MAX_THREADS", "__version__", "N_BURST_COLS", "PARAM_NAMES", "simulate_batch",
    "simulate_one", "status_messages", "validate_params", "_panic_for_tests",
]

PARAM_NAMES: List[str]
N_BURST_COLS: int
MAX_THREADS: int
__version__: str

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

def simulate_batch(
    params: npt.NDArray[np.float64],
    burst: CoreBurst,
    burst_rows: Optional[npt.NDArray[np.float64]],
    t_end: float,
    rtol: float,
    atol: float,
    max_steps: int,
    gravity: str,
    t_eval: Optional[npt.NDArray[np.float64]] = None,
    threads: Optional[int] = None,
    row_offset: int = 0,
) -> Dict[str, Any]: ...
def simulate_one(
    params: npt.NDArray[np.float64],
    burst: CoreBurst,
    t_end: float,
    rtol: float,
    atol: float,
    max_steps: int,
    gravity: str,
    t_eval: Optional[npt.NDArray[np.float64]] = None,
) -> Dict[str, Any]: ...
def validate_params(row: npt.NDArray[np.float64]) -> None: ...
def status_messages() -> List[Tuple[int, str]]: ...
def _panic_for_tests(in_parallel: bool) -> None: ...
