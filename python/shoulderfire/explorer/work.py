"""An explorer request's work and how it ends: the step budget that sizes a request before
it starts, each row's share of it, the cancellation flag a newer request or a client gone
sets, and the refusals (:class:`StateError` beside a control, :class:`RequestError` for
the whole request)."""
from __future__ import annotations

import threading
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..util.errors import InputError

#: The most integrator steps one request may take: about 1-3 s of this engine on one core.
#: A request is sized before it starts (rows x rounds x STEPS_PER_ROUND must fit) and every
#: row's step limit is its share of the budget, so even a stiff shooter whose every row
#: runs to its limit stops within the budget.
STEP_BUDGET = 40_000_000
#: A burst's steps per round at the default tolerance (the default shooter takes about 35).
STEPS_PER_ROUND = 40
#: What a round of a burst whose operating group times the shots costs, in fixed-rate
#: rounds: its events, about 2.6x the evaluations, each dearer. Measured 21-22x on the
#: lane walk (27-28x before it; 2,000 rows of 10 and 30 rounds, two threads;
#: docs/explore.md): 25 leaves a margin.
CYCLING_COST = 25
#: Rows of a population solved between two checks for cancellation.
CANCEL_CHUNK = 500


class StateError(InputError):
    """A bad control or request value: ``field`` is the control's key (or None for the whole request)."""


class RequestError(StateError):
    """A request refused as a whole (an unknown key, a state that is no object): HTTP 400."""


class Cancelled(Exception):
    """The request was cancelled: its client went away, or a newer request of the same page replaced it."""


@dataclass
class Work:
    """One request's work: its share of the step budget and its cancellation flag."""

    cancel: threading.Event

    def check(self) -> None:
        if self.cancel.is_set():
            raise Cancelled()

    @staticmethod
    def max_steps(rows: int, rounds: int, field: str, cycling: bool = False) -> int:
        """Each row's step limit for a request of ``rows`` bursts of ``rounds``: refused
        up front where the request cannot fit the budget at a normal burst's cost (a
        cycling burst's round priced at :data:`CYCLING_COST` fixed-rate rounds)."""
        cost = CYCLING_COST if cycling else 1
        need = rows * rounds * STEPS_PER_ROUND * cost
        if need > STEP_BUDGET:
            what = " timed by the operating group, each round the work of " \
                   f"{CYCLING_COST} fixed-rate ones" if cycling else ""
            raise StateError(f"this request would take the work of about {need:,} integrator steps ({rows:,} bursts "
                             f"of {rounds} rounds{what}); the explorer takes at most {STEP_BUDGET:,} in one request: "
                             "fewer rounds or shooters (the command line has no such limit)", field=field)
        from ..solve.simulation import DEFAULT_MAX_STEPS

        return int(min(DEFAULT_MAX_STEPS, STEP_BUDGET // (rows * cost)))


def over_budget(status: Any, max_steps: int) -> str:
    """What a request says of rows that stopped at its step limit."""
    from ..solve.results import Status

    n = int(np.count_nonzero(np.asarray(status) == int(Status.MAX_STEPS_REACHED)))
    return (f"; {n} burst(s) stopped at this request's step limit ({max_steps:,} steps each): the shooter is very "
            "stiff or the aim control very fast for its delay") if n else ""


def no_work() -> Work:
    return Work(threading.Event())
