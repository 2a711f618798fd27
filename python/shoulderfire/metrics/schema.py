"""The result schema: every engine output's name, SI unit and meaning, as the Rust core
exports it (``_core.RESULTS``), so that a new output is named once. The result objects
(:class:`~shoulderfire.SimulationResult`, :class:`~shoulderfire.BatchResult`) take their
engine fields from here, tables and frames their columns, and the docs their units."""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Callable, Dict, Iterator, Mapping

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


def one_solve(out: Mapping[str, Any], model: str) -> Dict[str, Any]:
    """The engine fields of one solve from the core's dict: Python floats and ints for
    its scalars, arrays for the rest."""
    convert: Dict[str, Callable[[Any], Any]] = {"real": float, "count": int, "status": int, "state": np.asarray}
    fields = {c.name: out[c.name] if c.kind == "shot" else convert[c.kind](out[c.name][0]) for c in columns(model)}
    if model != "spatial":  # the planar model's yaw outputs: zeros, so that every field is always set
        shots = np.shape(fields["shot_angles"])
        fields.update({c.name: np.zeros(shots) if c.kind == "shot" else 0.0 for c in yaw_only()})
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

