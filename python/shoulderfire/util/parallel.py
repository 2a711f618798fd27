"""Running chunks of work on an executor: none (in this process), any
``concurrent.futures`` executor, or a ``dask.distributed.Client``.

Results come back in submission order, so a reduction on the client sees the
same sequence whatever ran the chunks, and numbers do not depend on the executor.
"""
from __future__ import annotations

import collections
from typing import Any, Callable, Iterable, Iterator, Optional, Tuple

from .errors import InputError


def check_executor(executor: Any) -> Any:
    if executor is not None and not callable(getattr(executor, "submit", None)):
        raise InputError(
            "`executor` must have a submit() method: a concurrent.futures executor or a "
            f"dask.distributed Client, got {type(executor).__name__}")
    return executor


def _is_dask(executor: Any) -> bool:
    return type(executor).__module__.split(".")[0] == "distributed"


def map_ordered(fn: Callable[..., Any], tasks: Iterable[Tuple[Any, ...]], executor: Any = None,
                max_in_flight: int = 64) -> Iterator[Any]:
    """Yield ``fn(*args)`` for each task, in order.

    With an executor, at most ``max_in_flight`` tasks are outstanding at once, so
    memory stays bounded however many tasks there are. If the consumer stops early
    (an error, KeyboardInterrupt), pending tasks are cancelled.
    """
    if executor is None:
        for args in tasks:
            yield fn(*args)
        return
    check_executor(executor)
    extra = {"pure": False} if _is_dask(executor) else {}
    window: "collections.deque" = collections.deque()
    try:
        for args in tasks:
            window.append(executor.submit(fn, *args, **extra))
            if len(window) >= max_in_flight:
                yield window.popleft().result()
        while window:
            yield window.popleft().result()
    finally:
        for fut in window:
            fut.cancel()


#: How long to wait for a Dask scheduler to answer (s).
CONNECT_TIMEOUT_S = 5


def dask_executor(scheduler: Optional[str] = None, workers: Optional[int] = None):
    """A dask Client on a running scheduler (``scheduler`` address) or on a new
    LocalCluster of ``workers`` processes. The caller closes it."""
    try:
        from dask.distributed import Client, LocalCluster
    except ImportError as exc:
        from .extras import install_hint

        raise ImportError(f"distributed runs need dask: {install_hint('dask')}") from exc
    if scheduler:
        import re

        if not re.fullmatch(r"(?:[a-z]+://)?[A-Za-z0-9_.\-]+(?::\d{1,5})?|(?:[a-z]+://)?\[[0-9A-Fa-f:]+\](?::\d{1,5})?",
                            scheduler):
            raise InputError(f"`scheduler` {scheduler!r} is not an address like tcp://host:8786")
        try:
            return Client(scheduler, timeout=CONNECT_TIMEOUT_S)
        except (OSError, ValueError, TypeError) as exc:  # unreachable, refused, timed out, malformed
            raise InputError(f"cannot reach the Dask scheduler at {scheduler!r} within "
                             f"{CONNECT_TIMEOUT_S} s: {exc}") from None
    if workers is None:
        raise InputError("give a scheduler address or a number of workers")
    cluster = LocalCluster(n_workers=int(workers), threads_per_worker=1, processes=True,
                           host="127.0.0.1", dashboard_address=":0")
    client = Client(cluster)
    setattr(client, "_shoulderfire_cluster", cluster)  # noqa: B010 - closed together with the client
    return client
