"""Progress bars for long work: a tqdm bar on stderr when it is a terminal and the work
takes longer than half a second, nothing otherwise (pipes, files, CI logs, ``--quiet``)."""
from __future__ import annotations

import sys
from typing import Any, Optional


class _Silent:
    """The bar when there is none."""

    def update(self, n: int = 1) -> None:
        pass

    def close(self) -> None:
        pass

    def __enter__(self) -> "_Silent":
        return self

    def __exit__(self, *exc: Any) -> None:
        pass


def bar(enabled: bool, total: Optional[int], desc: str, unit: str = "solve") -> Any:
    """A progress bar of ``total`` units (None: a counter), or a silent stand-in.
    ``enabled`` is the caller's ``progress`` argument: True or False, never "no"."""
    from .validation import flag

    if not flag("progress", enabled) or not sys.stderr.isatty():
        return _Silent()
    from tqdm.auto import tqdm

    return tqdm(total=total, unit=unit, unit_scale=True, desc=desc, file=sys.stderr, delay=0.5, leave=False)


def shown(b: Any) -> bool:
    """Whether ``b`` draws anything (work is split into steps only for a bar that does)."""
    return not isinstance(b, _Silent)
