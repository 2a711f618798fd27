"""shoulderfire: what a shooter's body does to an automatic weapon fired from the shoulder.

A two-body, two-degree-of-freedom man-gun model (weapon recoiling against the
shoulder, weapon and arms pitching about the shoulder) driven by propellant-gas
pulses, solved by an adaptive Dormand-Prince integrator in a Rust core.

Quick start::

    import shoulderfire as sf
    res = sf.simulate()                      # Table 1, 3-round burst
    print(res.theta_end, res.peak_recoil)    # rad, m
    batch = sf.simulate_batch({"C2": [30.0, 60.0, 90.0]})
"""
from ._core import InputError
from .burst import SHAPES, Burst
from .engine import (GRAVITY_MODES, OUTPUTS, BatchResult, SimulationResult, Status, simulate,
                     simulate_batch)
from .params import DEG, Params
from .calibration import CalibrationWarning, calibrate
from .optimization import optimize

__version__ = "0.1.0"

__all__ = [
    "BatchResult", "Burst", "CalibrationWarning", "DEG", "calibrate", "optimize", "GRAVITY_MODES", "InputError", "OUTPUTS", "Params", "SHAPES",
    "SimulationResult", "Status", "simulate", "simulate_batch", "__version__",
]
