"""Plots (matplotlib, imported lazily). Every function takes ``ax=None`` (or
``axes=None`` for multi-panel figures) and returns what it drew on."""
from __future__ import annotations

from typing import Any, Optional, Sequence

import numpy as np

#: Trajectory quantities: (label, unit, function of a result giving the values).
QUANTITIES = {
    "recoil": ("Recoil x - X0", "mm", lambda r: 1e3 * r.recoil),
    "velocity": ("Recoil velocity", "m/s", lambda r: r.xdot),
    "pitch": ("Pitch theta - theta0", "mrad", lambda r: 1e3 * r.pitch),
    "pitch_rate": ("Pitch rate", "rad/s", lambda r: r.thetadot),
}


def _pyplot():
    try:
        import matplotlib

        if matplotlib.get_backend().lower() not in ("agg",) and not _has_display():
            matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError as exc:  # pragma: no cover - depends on the environment
        raise ImportError("plotting needs matplotlib: pip install 'shoulderfire[plot]'") from exc
    return plt


def _has_display() -> bool:
    import os

    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


def _new_ax(ax):
    if ax is not None:
        return ax
    return _pyplot().subplots(figsize=(6.4, 3.6), layout="constrained")[1]


def plot_quantity(result: Any, quantity: str = "pitch", ax: Any = None, label: Optional[str] = None,
                  shots: bool = True, **line_kw: Any):
    """Plot one quantity of a :class:`~shoulderfire.SimulationResult` against time (ms).

    Parameters
    ----------
    quantity : {"recoil", "velocity", "pitch", "pitch_rate"}
        Recoil displacement x - X0 (mm), recoil velocity (m/s), pitch theta - theta0
        (mrad) or pitch rate (rad/s).
    shots : bool
        Mark each shot's start with a faint vertical line.
    """
    if quantity not in QUANTITIES:
        raise ValueError(f"`quantity` must be one of {list(QUANTITIES)}, got {quantity!r}")
    name, unit, fn = QUANTITIES[quantity]
    ax = _new_ax(ax)
    ax.plot(1e3 * result.t, fn(result), label=label, **line_kw)
    if shots:
        for ts in result.burst.shot_times:
            ax.axvline(1e3 * ts, color="0.85", lw=0.8, zorder=0)
    ax.set_xlabel("Time (ms)")
    ax.set_ylabel(f"{name} ({unit})")
    ax.grid(True, alpha=0.3)
    return ax


def plot_trajectory(result: Any, quantities: Sequence[str] = ("recoil", "velocity", "pitch"),
                    axes: Any = None, label: Optional[str] = None, title: Optional[str] = None):
    """The paper's Figure 3: recoil displacement, recoil velocity and pitch against time.

    Returns the array of axes (one per quantity).
    """
    if axes is None:
        plt = _pyplot()
        fig, axes = plt.subplots(len(quantities), 1, figsize=(6.4, 2.4 * len(quantities)),
                                 sharex=True, layout="constrained")
        fig.suptitle(title or "Man-gun response to the burst")
    axes = np.atleast_1d(axes)
    for ax, q in zip(axes, quantities):
        plot_quantity(result, q, ax=ax, label=label)
        if ax is not axes[-1]:
            ax.set_xlabel("")
    if label is not None:
        axes[0].legend(loc="best", fontsize="small")
    return axes


def plot_overlay(results: Sequence[Any], labels: Sequence[str], quantities: Sequence[str] = ("recoil", "pitch"),
                 axes: Any = None, title: Optional[str] = None):
    """Several trajectories overlaid, e.g. one parameter swept. Returns the axes."""
    if len(results) != len(labels):
        raise ValueError(f"`results` and `labels` need equal lengths, got {len(results)} and {len(labels)}")
    for res, lab in zip(results, labels):
        axes = plot_trajectory(res, quantities, axes=axes, label=lab, title=title)
    return axes


def save(fig_or_ax: Any, path: str, dpi: int = 120) -> str:
    """Save the figure holding ``fig_or_ax`` to ``path`` (written to a temporary file
    first and renamed, so an interrupted run never leaves a truncated image)."""
    import os
    import tempfile

    obj = fig_or_ax.flat[0] if isinstance(fig_or_ax, np.ndarray) else fig_or_ax
    fig = obj if hasattr(obj, "savefig") else obj.get_figure()
    directory = os.path.dirname(os.path.abspath(path))
    suffix = os.path.splitext(path)[1] or ".png"
    fd, tmp = tempfile.mkstemp(prefix=".shoulderfire-", suffix=suffix, dir=directory)
    os.close(fd)
    try:
        fig.savefig(tmp, dpi=dpi)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
    _pyplot().close(fig)
    return path
