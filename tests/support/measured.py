"""Synthetic measured records, as a test range would write them: the model solved from
the trigger at ``t0`` of the record's clock, the shooter at rest before it (samples at
negative times included), every channel with white sensor noise of a stated sd."""
import numpy as np

import shoulderfire as sf

#: The sensors: 0.2 mm on the recoil, 0.1 mrad on pitch and yaw (SI).
NOISE = {"recoil": 0.2e-3, "pitch": 0.1e-3, "yaw": 0.1e-3}
#: The model's channel -> the simulation's series.
_SERIES = {"recoil": "recoil", "pitch": "pitch", "yaw": "yaw", "velocity": "xdot"}


def record(truth, burst, t0, seed, channels=("recoil", "pitch"), start=-0.02, end=0.5, rate=1000.0, noise=None):
    """{"t": record clock (s), channel: SI} at ``rate`` Hz from ``start`` to ``end`` s, the
    first shot at ``t0``."""
    noise = NOISE if noise is None else noise
    t = np.arange(start, end, 1.0 / rate)
    tm = t - t0
    after = tm > 0
    sim = sf.simulate(truth, burst, t_eval=tm[after], t_end=end - t0 + 0.01, rtol=1e-11, atol=1e-14)
    rng = np.random.default_rng(seed)
    out = {"t": t}
    for c in channels:
        clean = np.zeros(t.size)
        clean[after] = getattr(sim, _SERIES[c])
        out[c] = clean + rng.normal(0.0, noise.get(c, 0.02), t.size)
    return out


def write_csv(path, data):
    """A record as a CSV file with units in the header (ms, mm, mrad)."""
    scale = {"t": ("ms", 1e3), "recoil": ("mm", 1e3), "pitch": ("mrad", 1e3), "yaw": ("mrad", 1e3),
             "velocity": ("m/s", 1.0)}
    cols = list(data)
    lines = [",".join(f"{c} ({scale[c][0]})" for c in cols)]
    lines += [",".join(f"{scale[c][1] * data[c][i]:.9g}" for c in cols) for i in range(data["t"].size)]
    path.write_text("\n".join(lines) + "\n")
    return path
