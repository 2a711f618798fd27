"""Integrals of a shot's pulse that the inputs report (the jet's share a muzzle device acts
on), by quadrature of the core's force between its breakpoints."""
from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:  # the burst calls this module (Burst.jet_impulse), not it the burst
    from ..inputs.burst import Burst

__all__ = ["jet_impulse"]


def jet_impulse(one_shot: "Burst") -> float:
    """The impulse of the gas jet of ``one_shot`` (a one-round burst; N s): its pulse's
    part after muzzle exit (``barrel_time``). Gauss-Legendre (24 nodes) on each smooth
    piece between the pulse's breakpoints: exact to rounding for the shapes' pieces."""
    end = one_shot.duration
    edges = one_shot.breakpoints(end)
    edges = np.unique(np.clip(np.append(edges, [one_shot.barrel_time, end]), one_shot.barrel_time, end))
    x, w = np.polynomial.legendre.leggauss(24)
    total = 0.0
    for a, b in zip(edges[:-1], edges[1:]):
        if b > a:
            t = 0.5 * (b - a) * x + 0.5 * (a + b)
            total += 0.5 * (b - a) * float(w @ one_shot.force(t, end))
    return total
