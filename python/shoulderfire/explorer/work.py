"""An explorer request's work and how it ends: the step budget that sizes a request before
it starts, each row's share of it, the cancellation flag a newer request or a client gone
sets, and the refusals (:class:`StateError` beside a control, :class:`RequestError` for
the whole request)."""
from __future__ import annotations

import threading
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Dict, NamedTuple

import numpy as np

from ..util.errors import InputError

if TYPE_CHECKING:  # pragma: no cover
    from ..inputs.burst import Burst

#: The most integrator steps one request may take, in fixed-rate steps: 1.4-2.2 s of this
#: engine on two threads (36-54 ns a step on a shared AMD EPYC with AVX-512). A request is
#: sized before it starts (its rows' rounds x steps per round x each step's cost,
#: :data:`PRICES`, must fit) and every row's step limit is its share of the budget at its step's cost, so even a
#: stiff shooter whose every row runs to its limit stops within the budget, and a row that
#: takes the steps per round its request was priced at is never stopped.
STEP_BUDGET = 40_000_000


class Price(NamedTuple):
    """What one round of a burst costs the budget, by what times its shots."""

    #: Integrator steps per round at the default tolerance.
    steps_per_round: int
    #: What one step costs, in fixed-rate steps.
    step_cost: int
    #: The timing in a refusal's words.
    words: str

    def rows_within(self, rounds: int) -> int:
        """The most bursts of ``rounds`` that one request may hold at this price."""
        return STEP_BUDGET // (rounds * self.steps_per_round * self.step_cost)


#: Each timing's price (:func:`shot_timing` names it). Steps per round: the most that 200
#: shooters (K1, K2, C1, C2 lognormal, relative sd 0.1) took over the explorer's presets,
#: rounded up (benches/explorer_budget.py). Measured: fixed rate 38; the operating group's
#: impulse drive in automatic 64 (the median 55), semi 86, the port drive 92 (every lower
#: and upper). A step's cost: a row whose operating group times the shots integrates the
#: carrier with the weapon and locates its events. Measured 9.8-12.0 on the lane walk
#: (benches/explorer_budget.py, two runs: automatic 10.6-11.6, semi 9.8-10.4, the port drive
#: 10.7-12.0; 2,000 shooters of 10 rounds, two threads; docs/explore.md): 13.
PRICES: Dict[str, Price] = {
    "fixed": Price(40, 1, "at a fixed rate"),
    "automatic": Price(70, 13, "automatic, the impulse drive"),
    "semi": Price(90, 13, "semi, the impulse drive"),
    "port": Price(95, 13, "the port drive"),
}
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
    def max_steps(rows: int, burst: "Burst", field: str) -> int:
        """Each row's step limit for a request of ``rows`` bursts like ``burst``: refused up
        front where the request cannot fit the budget at its timing's steps per round and
        step cost (:data:`PRICES`)."""
        timing = shot_timing(burst)
        price = PRICES[timing]
        cost = price.step_cost
        if rows > price.rows_within(burst.rounds):
            need = rows * burst.rounds * price.steps_per_round * cost
            what = f" timed by the operating group ({price.words}), each step the work of {cost} " \
                   "fixed-rate ones" if timing != "fixed" else ""
            raise StateError(f"this request would take the work of about {need:,} integrator steps ({rows:,} bursts "
                             f"of {burst.rounds} rounds{what}); the explorer takes at most {STEP_BUDGET:,} in one "
                             "request: fewer rounds or shooters (the command line has no such limit)", field=field)
        from ..solve.simulation import DEFAULT_MAX_STEPS

        return int(min(DEFAULT_MAX_STEPS, STEP_BUDGET // (rows * cost)))


def shot_timing(burst: "Burst") -> str:
    """What times a burst's shots, as :data:`PRICES` names it: ``"fixed"`` (the
    cyclic rate), or the operating group's ``"port"`` drive, else its mode (``"automatic"``,
    ``"semi"``) with the impulse drive."""
    group = burst.group
    if group is None or not group.cycles:
        return "fixed"
    return "port" if group.drive == "port" else group.mode


def over_budget(status: Any, max_steps: int) -> str:
    """What a request says of rows that stopped at its step limit."""
    from ..solve.results import Status

    n = int(np.count_nonzero(np.asarray(status) == int(Status.MAX_STEPS_REACHED)))
    return (f"; {n} burst(s) stopped at this request's step limit ({max_steps:,} steps each): the shooter is very "
            "stiff or the aim control very fast for its delay") if n else ""


def no_work() -> Work:
    return Work(threading.Event())
