"""Plots (matplotlib, imported lazily). Every function takes ``ax=None`` (or
``axes=None`` for multi-panel figures) and returns what it drew on."""
from __future__ import annotations

import os
from typing import Any, Optional, Sequence, Tuple

import numpy as np

from ..metrics.outputs import impact_offsets

#: Trajectory quantities: (label, unit, function of a result giving the values).
QUANTITIES = {
    "recoil": ("Recoil x - X0", "mm", lambda r: 1e3 * r.recoil),
    "velocity": ("Recoil velocity", "m/s", lambda r: r.xdot),
    "pitch": ("Pitch theta - theta0", "mrad", lambda r: 1e3 * r.pitch),
    "pitch_rate": ("Pitch rate", "rad/s", lambda r: r.thetadot),
    "yaw": ("Yaw psi - psi0 (+ left)", "mrad", lambda r: 1e3 * r.yaw),
    "shoulder_force": ("Shoulder force F_s", "N", lambda r: r.shoulder_force),
}


def _pyplot():
    try:
        import matplotlib

        if matplotlib.get_backend().lower() not in ("agg",) and not _has_display():
            matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError as exc:  # pragma: no cover - depends on the environment
        from ..util.extras import install_hint

        raise ImportError(f"plotting needs matplotlib: {install_hint('plot')}") from exc
    return plt


def _has_display() -> bool:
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
    quantity : {"recoil", "velocity", "pitch", "pitch_rate", "yaw", "shoulder_force"}
        Recoil displacement x - X0 (mm), recoil velocity (m/s), pitch theta - theta0
        (mrad), pitch rate (rad/s), the spatial model's yaw psi - psi0 (mrad) or the
        force of the weapon on the shoulder K1 (X0 - x) - C1 x_dot (N; its peak marked).
    shots : bool
        Mark each shot's start with a faint vertical line.
    """
    if quantity not in QUANTITIES:
        raise ValueError(f"`quantity` must be one of {list(QUANTITIES)}, got {quantity!r}")
    name, unit, fn = QUANTITIES[quantity]
    ax = _new_ax(ax)
    ax.plot(1e3 * result.t, fn(result), label=label, **line_kw)
    if quantity == "shoulder_force" and label is None:
        peak, t_peak = result.peak_shoulder_force, result.shoulder_force_time
        ax.plot(1e3 * t_peak, peak, "v", color="C3", label=f"peak {peak:.0f} N at {1e3 * t_peak:.1f} ms")
        ax.legend(loc="upper right", fontsize="small")
    if shots:
        first = not any(line.get_label() == "shot starts" for line in ax.lines)  # one legend entry per axes
        for k, ts in enumerate(result.burst.shot_times):
            ax.axvline(1e3 * ts, color="0.85", lw=0.8, zorder=0, label="shot starts" if k == 0 and first else None)
    ax.set_xlabel("Time (ms)")
    ax.set_ylabel(f"{name} ({unit})")
    ax.grid(True, alpha=0.3)
    return ax


def plot_trajectory(result: Any, quantities: Optional[Sequence[str]] = None,
                    axes: Any = None, label: Optional[str] = None, title: Optional[str] = None):
    """The paper's Figure 3: recoil displacement, recoil velocity and pitch against
    time, then the shoulder force and, for the spatial model, the yaw (the default
    ``quantities``; the paper's three with ``("recoil", "velocity", "pitch")``).

    Returns the array of axes (one per quantity).
    """
    if quantities is None:
        quantities = ("recoil", "velocity", "pitch", "shoulder_force") + (("yaw",) if result.model == "spatial"
                                                                          else ())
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
    axes[0].legend(loc="best", fontsize="small")  # the shot starts (and the labels of overlaid runs)
    return axes


def plot_overlay(results: Sequence[Any], labels: Sequence[str], quantities: Sequence[str] = ("recoil", "pitch"),
                 axes: Any = None, title: Optional[str] = None):
    """Several trajectories overlaid, e.g. one parameter swept. Returns the axes."""
    if len(results) != len(labels):
        raise ValueError(f"`results` and `labels` need equal lengths, got {len(results)} and {len(labels)}")
    for res, lab in zip(results, labels):
        axes = plot_trajectory(res, quantities, axes=axes, label=lab, title=title)
    return axes


def check_format(path: str) -> str:
    """The image format that ``path``'s extension names (png without one), or an
    InputError listing the formats matplotlib can write."""
    from matplotlib.backend_bases import FigureCanvasBase

    from ..util.errors import InputError

    fmt = os.path.splitext(path)[1].lstrip(".").lower() or "png"
    supported = FigureCanvasBase.get_supported_filetypes()
    if fmt not in supported:
        raise InputError(f"cannot draw {path!r}: unknown image format {fmt!r}; "
                         f"use one of {', '.join(sorted(supported))}")
    return fmt


def save(fig_or_ax: Any, path: str, dpi: int = 120) -> str:
    """Save the figure holding ``fig_or_ax`` (a figure, an axes or an array of axes)
    to ``path`` (str or pathlib.Path) atomically, and close it. Returns the path as str."""
    from ..util._io import atomic_path
    from ..util.validation import path as check_path

    path = check_path("path", path)
    obj = fig_or_ax.flat[0] if isinstance(fig_or_ax, np.ndarray) else fig_or_ax
    fig = obj if hasattr(obj, "savefig") else obj.get_figure()
    fmt = check_format(path)
    try:
        with atomic_path(path) as tmp:
            fig.savefig(tmp, dpi=dpi, format=fmt)
    finally:
        _pyplot().close(fig)
    return path


# ------------------------------------------------------------------ analyses

def _objective_display(name: str):
    """(label, display unit, display scale) of a registry output."""
    from ..metrics.outputs import OUTPUTS

    out = OUTPUTS[name]
    return out.label, out.display_unit, out.display_scale


def plot_oat(result: Any, ax: Any = None, title: Optional[str] = None):
    """The paper's Figure 5: the objective against each parameter's factor."""
    ax = _new_ax(ax)
    label, unit, scale = _objective_display(result.objective)
    for name in result.names:
        ax.plot(result.factors[name], scale * result.curves[name], marker="o", ms=3, label=name)
    ax.axvline(1.0, color="0.6", lw=0.8, ls="--")
    ax.set_xlabel("Parameter / base value")
    ax.set_ylabel(f"{label} ({unit})")
    ax.set_title(title or "One-at-a-time sensitivity (Figure 5)")
    ax.legend(title="varied", fontsize="small")
    ax.grid(True, alpha=0.3)
    return ax


def plot_tornado(result: Any, ax: Any = None, title: Optional[str] = None, reference: Any = None):
    """Horizontal bars of each parameter's spread (m at the range), largest on top.

    ``reference``: an optional ``{name: spread}`` (e.g. the paper's) drawn beside.
    """
    ax = _new_ax(ax)
    names = list(reversed(result.ranking))
    y = np.arange(len(names))
    angle = result.objective in ("theta_end", "peak_pitch", "shot_mean", "shot_spread", "shot_sd")
    h = 0.38 if reference else 0.7
    ax.barh(y + (h / 2 if reference else 0), [result.spread[n] for n in names], height=h, label="shoulderfire")
    if reference:
        ax.barh(y - h / 2, [reference.get(n, np.nan) for n in names], height=h, label="paper", color="0.6")
        ax.legend(fontsize="small", loc="lower right")
    ax.set_yticks(y, names)
    ax.set_xlabel(f"Spread at {result.range_m:g} m (m)" if angle else "Spread (m)")
    ax.set_title(title or "Spread of the impact point, each parameter swept")
    ax.grid(True, axis="x", alpha=0.3)
    return ax


def plot_impacts(result: Any, ax: Any = None, title: Optional[str] = None, max_points: int = 20000):
    """The burst's impact pattern on the target face at ``result.range_m``.

    The model is planar (pitch only), so impacts spread vertically: each shot
    number gets a column; the mean point of impact (MPI) and the R50 band
    (MPI +- R50) are drawn across. With ``keep="all"`` every impact (up to
    ``max_points`` shooters) is drawn; otherwise each shot's mean +- sd.
    """
    ax = _new_ax(ax)
    imp = result.summary["impact"]
    shots = np.arange(1, result.rounds + 1)
    if result.outputs is None:  # keep="summary": no single impact to draw; say so on the plot
        ax.text(0.98, 0.98, "summary run: shot means +- sd only\n(keep='all' draws every impact)",
                transform=ax.transAxes, fontsize="x-small", color="0.3", ha="right", va="top")
    if result.outputs is not None:
        offsets = impact_offsets(result.outputs["launch_angles"][:max_points], result.range_m)
        for k in range(result.rounds):
            ax.plot(np.full(offsets.shape[0], shots[k]), offsets[:, k], "o", ms=2, alpha=0.15, color="C0",
                    label="impacts" if k == 0 else None, rasterized=True)
    ax.errorbar(shots, imp["per_shot_mean"], yerr=imp["per_shot_sd"], fmt="s", color="C3", capsize=4,
                label="shot mean +- sd")
    mpi, r50 = imp["mpi"], imp["r50"]
    ax.axhline(mpi, color="k", lw=1.2, label=f"MPI {mpi:.3f} m")
    ax.axhspan(mpi - r50, mpi + r50, color="C1", alpha=0.15, label=f"R50 {r50:.3f} m")
    ax.axhline(0.0, color="0.5", lw=0.8, ls=":", label="aim point")
    ax.set_xticks(shots)
    ax.set_xlabel("Shot number in the burst")
    ax.set_ylabel(f"Vertical impact offset at {result.range_m:g} m (m)")
    ax.set_title(title or f"Impact pattern of {result.n:,} shooters")
    ax.legend(fontsize="small", loc="upper left")
    ax.grid(True, alpha=0.3)
    return ax


def plot_theta_histogram(result: Any, ax: Any = None, bins: int = 60, title: Optional[str] = None):
    """Histogram of theta_end (mrad) over the population (from the quantile sketch,
    so it needs no kept samples)."""
    ax = _new_ax(ax)
    vals, counts = result.theta_sketch.bins()
    if vals.size:
        edges = np.linspace(vals.min(), vals.max(), bins + 1) if vals.max() > vals.min() else bins
        hist, edges = np.histogram(vals, bins=edges, weights=counts)
        ax.stairs(hist / max(hist.sum(), 1) / np.diff(edges * 1e3), edges * 1e3, fill=True, alpha=0.6)
    s = result.summary["theta_end"]
    ax.axvline(1e3 * s["mean"], color="k", lw=1.2, label=f"mean {1e3 * s['mean']:.3f} mrad")
    for p, color, ls in ((5, "C3", "--"), (95, "C2", ":")):
        v = 1e3 * s["percentiles"][p]
        ax.axvline(v, color=color, ls=ls, lw=1.4, label=f"P{p} {v:.3f} mrad")
    ax.set_xlabel("theta_end (mrad)")
    ax.set_ylabel("Probability density (1/mrad)")
    ax.set_title(title or "Pitch at t_end (theta_end)")
    ax.legend(fontsize="small")
    ax.grid(True, alpha=0.3)
    return ax


def plot_indices(result: Any, ax: Any = None, title: Optional[str] = None):
    """Sobol (S1, ST) or Morris (mu*) bars with confidence intervals."""
    ax = _new_ax(ax)
    names = list(result.names)
    x = np.arange(len(names))
    if result.method == "sobol":
        w = 0.38
        ax.bar(x - w / 2, result.indices["S1"], w, yerr=result.indices["S1_conf"], capsize=3, label="S1 (first order)")
        ax.bar(x + w / 2, result.indices["ST"], w, yerr=result.indices["ST_conf"], capsize=3, label="ST (total)")
        ax.set_ylabel("Sobol index (fraction of variance)")
        ax.legend(fontsize="small")
        default = f"Sobol indices of {result.objective}"
    else:
        unit, scale = result.display()
        ax.bar(x, scale * result.indices["mu_star"], 0.6, yerr=scale * result.indices["mu_star_conf"], capsize=3,
               label="mu*")
        ax.plot(x, scale * result.indices["sigma"], "kD", label="sigma")
        ax.set_ylabel(f"Elementary effect of {result.objective} ({unit})")
        ax.legend(fontsize="small")
        default = f"Morris screening of {result.objective}"
    ax.set_xticks(x, names)
    ax.set_title(title or default)
    ax.grid(True, axis="y", alpha=0.3)
    return ax


def plot_calibration(result: Any, axes: Any = None, title: Optional[str] = None):
    """Measured (points) against fitted (line) for each calibrated channel, each with
    its residuals (model - data) below and, where stated, the noise band of +-2 sd."""
    labels = {"recoil": ("Recoil x - X0", "mm", 1e3), "velocity": ("Recoil velocity", "m/s", 1.0),
              "pitch": ("Pitch theta - theta0", "mrad", 1e3), "yaw": ("Yaw psi - psi0", "mrad", 1e3)}
    chans = [c for c in labels if c in result.residual_rms]
    if axes is None:
        fig, axes = _pyplot().subplots(2 * len(chans), 1, figsize=(7.0, 3.4 * len(chans)), sharex=True,
                                       layout="constrained", squeeze=False,
                                       gridspec_kw={"height_ratios": [3, 1] * len(chans)})
        axes = axes[:, 0]
        fig.suptitle(title or f"Calibration ({result.model_label}): {result.message.split(':')[0]}, "
                     f"chi-square per degree {result.quality.chi2 / result.quality.dof:.3g}", fontsize="small")
    axes = np.atleast_1d(axes)
    for i, c in enumerate(chans):
        ax, res_ax = axes[2 * i], axes[2 * i + 1] if len(axes) > 2 * i + 1 else None
        name, unit, k = labels[c]
        for j, (d, f) in enumerate(zip(result.trials, result.fits)):
            if c not in d:
                continue
            t_ms = 1e3 * d["t"]
            ax.plot(t_ms, k * d[c], ".", ms=2, color="0.45", label="measured" if j == 0 else None)
            ax.plot(t_ms, k * f[c], "-", lw=1.2, color=f"C{3 + j}",
                    label=(f"fitted (RMS {k * result.residual_rms[c]:.3g} {unit})" if j == 0 else None))
            if res_ax is not None:
                res_ax.plot(t_ms, k * (f[c] - d[c]), ".", ms=1.5, color=f"C{3 + j}")
        ax.set_ylabel(f"{name} ({unit})")
        ax.legend(fontsize="small")
        ax.grid(True, alpha=0.3)
        if res_ax is not None:
            res_ax.axhline(0.0, color="0.3", lw=0.8)
            if result.quality.stated_noise:
                sd = k / result.weights[c]
                res_ax.axhspan(-2 * sd, 2 * sd, color="C0", alpha=0.15, label="+-2 sd of the stated noise")
                res_ax.legend(fontsize="x-small", loc="upper right")
            res_ax.set_ylabel(f"resid. ({unit})", fontsize="small")
            res_ax.grid(True, alpha=0.3)
    axes[-1].set_xlabel("Time on the record's clock (ms)")
    return axes


def plot_convergence(result: Any, ax: Any = None, title: Optional[str] = None):
    """Best objective per generation of a design optimisation."""
    ax = _new_ax(ax)
    h = np.asarray(result.history)
    ax.plot(np.arange(1, h.size + 1), h, marker="o", ms=3, label="best of the generation")
    base = getattr(result, "baseline", None)
    if base is not None and np.isfinite(base):  # the starting design: what the optimisation gained
        ax.axhline(base, color="0.4", ls="--", lw=1.2, label=f"baseline (the given design): {base:.4g}")
        gain = (base - result.fun) if not result.maximized else (result.fun - base)
        ax.plot([], [], " ", label=f"optimum {result.fun:.4g} ({'+' if gain >= 0 else ''}{gain:.3g} better)")
        ax.legend(fontsize="small", loc="best")
    if h.size and (h > 0).all() and h.max() > 20 * h.min() and (base is None or base > 0):
        ax.set_yscale("log")
    ax.set_xlabel("Generation")
    ax.set_ylabel(f"Best {result.objective}" + (f" ({result.unit})" if result.unit else ""))
    best = ", ".join(f"{n} = {v:.4g}" for n, v in result.values.items())
    ax.set_title(title or f"Optimisation: {best}", fontsize="small")
    ax.grid(True, alpha=0.3)
    return ax


def _target_outline(ax: Any, target: Any) -> None:
    """The target's outline on the face (m)."""
    from matplotlib.patches import Ellipse, Rectangle

    w, h, c = target.width, target.height, (target.center_h, target.center_v)
    label = f"target {w:g} m x {h:g} m" if target.shape != "silhouette" else \
        f"{target.name or 'silhouette'} {w:g} m x {h:g} m"
    if target.shape == "silhouette":
        for i, (h0, h1, v0, v1) in enumerate(target.rectangles()):
            ax.add_patch(Rectangle((h0, v0), h1 - h0, v1 - v0, fill=False, ec="k", lw=1.5, ls="--",
                                   label=label if i == 0 else None))
        return
    patch = (Rectangle((c[0] - w / 2, c[1] - h / 2), w, h) if target.shape == "rectangle"
             else Ellipse(c, w, h))
    patch.set(fill=False, ec="k", lw=1.5, ls="--", label=label)
    ax.add_patch(patch)


def _target_face(ax: Any, range_m: float, target: Any, title: str, legend_size: str):
    """What every picture of the target face shares: the target, the aim point, equal
    axes in m at the range, the title and the legend."""
    if target is not None:
        _target_outline(ax, target)
    ax.plot(0.0, 0.0, "+", color="0.3", ms=12, label="aim point")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel(f"Horizontal impact offset at {range_m:g} m (m, + right)")
    ax.set_ylabel(f"Vertical impact offset at {range_m:g} m (m, + up)")
    ax.set_title(title)
    ax.legend(fontsize=legend_size, loc="best")
    ax.grid(True, alpha=0.3)
    return ax


def _circle(ax: Any, center: Tuple[float, float], radius: float, **kw: Any) -> None:
    from matplotlib.patches import Circle

    ax.add_patch(Circle(center, radius, fill=False, **kw))


def plot_pattern(result: Any, ax: Any = None, target: Any = None, title: Optional[str] = None,
                 max_points: int = 20000):
    """The two-dimensional impact pattern of a Monte Carlo population on the target face
    at ``result.range_m``: impacts coloured by shot number (with ``keep="all"``; up to
    ``max_points`` shooters), each shot's mean, the MPI, the R50 and R90 circles about
    it and the target's outline (``target``, default the run's). h is positive to the
    shooter's right, v up (m)."""
    ax = _new_ax(ax)
    g = result.summary["group"]
    target = target if target is not None else result.target
    if result.outputs is not None:
        from ..metrics.outputs import impact_points

        v = result.outputs["launch_angles"]
        h = result.outputs.get("launch_angles_h", np.zeros_like(v))
        pts = impact_points(h[:max_points], v[:max_points], result.range_m)
        for k in range(result.rounds):
            ax.plot(pts[:, k, 0], pts[:, k, 1], "o", ms=2, alpha=0.25, color=f"C{k % 10}",
                    label=f"shot {k + 1}", rasterized=True)
    if result.outputs is None:  # keep="summary" holds no single impact: say so instead of drawing none
        ax.text(0.02, 0.02, "summary run: each shot's mean and the MPI's circles only\n(keep='all' draws every "
                "impact)", transform=ax.transAxes, fontsize="x-small", color="0.3", va="bottom")
    ax.plot(g["track_h"], g["track_v"], "-s", color="k", ms=4, lw=1, label="mean of each shot")
    mpi = (g["mpi_h"], g["mpi_v"])
    # Hollow, as on the burst track: the MPI often sits on a shot's mean and must not hide it.
    ax.plot(*mpi, "o", mfc="none", mec="C3", mew=2, ms=14, label=f"MPI ({mpi[0]:.3f}, {mpi[1]:.3f}) m", zorder=1)
    _circle(ax, mpi, g["r50"], ec="C3", lw=1.5, label=f"R50 {g['r50']:.3f} m")
    _circle(ax, mpi, g["r90"], ec="C3", lw=1.0, ls=":", label=f"R90 {g['r90']:.3f} m")
    return _target_face(ax, result.range_m, target, title or f"Impact pattern of {result.n:,} shooters",
                        "x-small")


def _shot_colors(rounds: int) -> list:
    """One distinct colour per shot number (tab10, then tab20 for longer bursts, cycled)."""
    plt = _pyplot()
    cmap = plt.get_cmap("tab10" if rounds <= 10 else "tab20")
    return [cmap(k % cmap.N) for k in range(rounds)]


def plot_track(result: Any, range_m: float = 100.0, ax: Any = None, target: Any = None,
               title: Optional[str] = None):
    """One burst's climb and drift: the impact of each shot (numbered, joined in
    firing order) on the target face at ``range_m`` (m), with the group's MPI and the
    target's outline when given. h is positive to the shooter's right, v up (m)."""
    ax = _new_ax(ax)
    pts = result.impact_points(range_m)
    ax.plot(pts[:, 0], pts[:, 1], "-", color="0.6", lw=1, zorder=1)
    # Shots are discrete: one colour each from a qualitative map, numbered beside the
    # point, not a continuous colour bar.
    colors = _shot_colors(len(pts))
    ax.scatter(pts[:, 0], pts[:, 1], c=colors, s=44, zorder=3, edgecolors="k", linewidths=0.5,
               label=f"impacts, shots 1-{len(pts)} in firing order")
    for k, (h, v) in enumerate(pts):
        ax.annotate(str(k + 1), (h, v), textcoords="offset points", xytext=(6, 4), fontsize="small",
                    color=colors[k], fontweight="bold")
    mpi = pts.mean(axis=0)
    # A hollow marker under the shots: the MPI can sit on a shot (one round, or symmetry) without hiding it.
    ax.plot(*mpi, "o", mfc="none", mec="C3", mew=2, ms=14, zorder=2, label=f"MPI ({mpi[0]:.3f}, {mpi[1]:.3f}) m")
    return _target_face(ax, range_m, target,
                        title or f"Climb and drift of one {len(pts)}-round burst ({result.model} model)", "small")


def plot_comparison(result: Any, ax: Any = None, output: Optional[str] = None, title: Optional[str] = None):
    """Each case's difference from the baseline in ``output`` (the first compared by
    default), in the output's display unit, with the confidence interval of the
    difference for a population."""
    from ..metrics.outputs import OUTPUTS

    ax = _new_ax(ax)
    name = output or result.outputs[0]
    if name not in result.outputs:
        raise ValueError(f"`output` must be one of the compared outputs {list(result.outputs)}, got {name!r}")
    out = OUTPUTS[name]
    scale = out.display_scale
    y = np.arange(len(result.cases))
    d = scale * np.asarray(result.diff[name])
    ax.barh(y, d, color=["0.7"] + ["C0"] * (len(y) - 1))
    if result.ci is not None:
        lo, hi = scale * result.ci[name][:, 0], scale * result.ci[name][:, 1]
        ax.errorbar(d[1:], y[1:], xerr=[d[1:] - lo[1:], hi[1:] - d[1:]], fmt="none", ecolor="k", capsize=4,
                    label=f"{100 * result.confidence:g} % CI ({result.n:,} shooters, common random numbers)")
        ax.legend(fontsize="small", loc="best")
    ax.axvline(0.0, color="k", lw=0.8)
    ax.set_yticks(y, [f"{c}\n(baseline)" if i == 0 else c for i, c in enumerate(result.cases)])
    ax.invert_yaxis()
    ax.set_xlabel(f"{name}: difference from the baseline ({out.display_unit or '1'})")
    ax.set_title(title or f"{name} against {result.cases[0]!r}", fontsize="small")
    ax.grid(True, axis="x", alpha=0.3)
    return ax


def plot_range_card(card: Any, ax: Any = None, title: Optional[str] = None):
    """P(hit) against range: the first round against P(>= 1 hit) of the burst (and the
    expected hits per round), with the population's 5-95 % band when the card has one."""
    ax = _new_ax(ax)
    r = card.ranges
    c = card.columns
    for key, color, label in (("first", "C0", "first round: P(hit)"),
                              ("any", "C3", f"{card.rounds}-round burst: P(>= 1 hit)")):
        ax.plot(r, c[key], "-o", color=color, ms=3, label=label + (" (mean)" if card.band is not None else ""))
        if card.band is not None:
            ax.fill_between(r, card.band[key][:, 0], card.band[key][:, 1], color=color, alpha=0.18, lw=0,
                            label=f"{label.split(':')[0]}: shooters' 5-95 %")
    # The expected hits per round is a hit fraction (0 to 1), the mean of the rounds' P(hit):
    # it shares the probability axis, and its label says what it is.
    ax.plot(r, c["expected"] / card.rounds, "--", color="0.35", lw=1.2,
            label=f"hit fraction: expected hits / {card.rounds} rounds")
    ax.set_xlabel("Range (m)")
    ax.set_ylabel("Probability, or hit fraction")
    ax.set_ylim(0.0, 1.02)
    ax.set_xlim(0.0, float(r[-1]) * 1.02)
    e = card.engagement
    who = "one shooter" if card.n == 1 else f"{card.n:,} shooters"
    ax.set_title(title or f"Hits on the {e.target.name or e.target.shape} target, {who}; aim sd "
                          f"{e.budget.aim_sd_mrad:g} mrad, dispersion {e.target.dispersion_mrad:g} mrad,\n"
                          f"wind {e.flight.crosswind:+g} m/s (sd {e.budget.wind_sd:g} m/s), "
                          f"zeroed at {e.flight.zero_range:g} m", fontsize="medium")
    ax.legend(fontsize="small", loc="upper right")
    ax.grid(True, alpha=0.3)
    return ax
