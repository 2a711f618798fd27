"""SIGTERM and SIGHUP as exceptions while a command runs, so that it winds down as after
Ctrl-C: partial output files removed, a cluster closed."""
from __future__ import annotations

import signal
import threading
from typing import Any, Dict


class Terminated(KeyboardInterrupt):
    """SIGTERM or SIGHUP, raised where the run is, so that it winds down as after Ctrl-C:
    partial output files removed, a cluster closed; the exit code is 128 + the signal."""

    def __init__(self, signum: int):
        super().__init__(signum)
        self.signum = signum


def catch_termination() -> Dict[int, Any]:
    """Turn SIGTERM and SIGHUP into :class:`Terminated` while the command runs (from the
    main thread only, where Python delivers signals); returns the handlers replaced."""
    if threading.current_thread() is not threading.main_thread():
        return {}

    def raise_terminated(signum: int, frame: Any) -> None:
        raise Terminated(signum)

    replaced = {}
    for name in ("SIGTERM", "SIGHUP"):
        signum = getattr(signal, name, None)
        if signum is not None:
            replaced[signum] = signal.signal(signum, raise_terminated)
    return replaced
