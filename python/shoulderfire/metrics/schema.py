"""The result schema: every engine output's name, SI unit and meaning, as the Rust core
exports it (``_core.RESULTS``), so that a new output is named once. The result objects
(:class:`~shoulderfire.SimulationResult`, :class:`~shoulderfire.BatchResult`) take their
engine fields from here, tables and frames their columns, and the docs their units."""
from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from typing import Any, Dict, Iterator, Mapping, Tuple

import numpy as np

from .. import _core


@dataclass(frozen=True)
class Column:
    """One engine output: its name, SI unit, meaning, whether only the spatial model
    (yaw) has it, and its kind: ``real`` (one float per solve), ``count`` (an integer
    counter), ``status`` (the outcome code), ``state`` (the state at t_end) or ``shot``
    (one value per shot)."""

    name: str
    unit: str
    doc: str
    yaw_only: bool
    kind: str


#: Every engine output by name, in the core's order.
RESULTS: Dict[str, Column] = {row[0]: Column(*row) for row in _core.RESULTS}


def columns(model: str) -> Iterator[Column]:
    """The engine outputs of ``model`` ("planar" or "spatial")."""
    return (c for c in RESULTS.values() if model == "spatial" or not c.yaw_only)


def yaw_only() -> Iterator[Column]:
    """The outputs only a model with yaw computes (zeros for the planar model)."""
    return (c for c in RESULTS.values() if c.yaw_only)


def scalars(model: str) -> Iterator[Column]:
    """The one-value-per-solve outputs of ``model`` (kinds real, count and status)."""
    return (c for c in columns(model) if c.kind in ("real", "count", "status"))


@functools.lru_cache(maxsize=None)
def _one_solve_plan(model: str) -> Tuple[Tuple[str, ...], Tuple[str, ...], Tuple[str, ...]]:
    """What :func:`one_solve` does for ``model``, worked out once: the columns it takes,
    and the yaw-only scalar and shot columns a planar solve fills with zeros."""
    zeros = tuple(yaw_only()) if model != "spatial" else ()
    return (tuple(c.name for c in columns(model)), tuple(c.name for c in zeros if c.kind != "shot"),
            tuple(c.name for c in zeros if c.kind == "shot"))


def one_solve(out: Mapping[str, Any], model: str) -> Dict[str, Any]:
    """The engine fields of one solve from the core's dict of one solve: its scalars
    Python floats and ints (as the core gives them), its state and shots one-dimensional
    arrays; the planar model's yaw outputs as zeros, so that every field is always set."""
    names, zero_reals, zero_shots = _one_solve_plan(model)
    fields = {name: out[name] for name in names}
    if zero_shots or zero_reals:
        shots = np.shape(fields["shot_angles"])
        fields.update({name: np.zeros(shots) for name in zero_shots})
        fields.update(dict.fromkeys(zero_reals, 0.0))
    return fields


def mark_failed(fields: Dict[str, Any], rows: Any, model: str) -> None:
    """Blank the outputs of ``rows`` (a mask, or True for a single solve) as the core
    blanks a failed solve's: every real, state and shot value NaN (how far it got, the
    counts and the status stay), so that a failed row can never pass for an answer."""
    for c in columns(model):
        if c.kind in ("real", "state", "shot") and c.name != "t_reached":
            if rows is True:
                fields[c.name] = np.full_like(np.asarray(fields[c.name], dtype=np.float64), np.nan) \
                    if c.kind != "real" else math.nan
            else:
                arr = np.array(fields[c.name], dtype=np.float64, copy=True)
                arr[rows] = np.nan
                fields[c.name] = arr


def batch(out: Mapping[str, Any], model: str) -> Dict[str, np.ndarray]:
    """The engine fields of a batch from the core's dict (one array per output); the
    planar model's yaw outputs are read-only zeros that take no memory."""
    fields = {c.name: out[c.name] for c in columns(model)}
    if model != "spatial":
        for c in yaw_only():
            like = fields["shot_angles"] if c.kind == "shot" else fields["theta_end"]
            fields[c.name] = np.broadcast_to(np.float64(0.0), np.shape(like))
    return fields

