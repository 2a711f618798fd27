"""Short representations of results: the status, the headline numbers with units and
the shapes of the arrays, for a REPL (``repr``) and a notebook (``_repr_html_``),
instead of every step of every array."""
from __future__ import annotations

import html
from typing import Any, Sequence, Tuple

Item = Tuple[str, str]


def shape(a: Any) -> str:
    """An array's shape as text, e.g. "(4, 101)"; "None" for none."""
    return "None" if a is None else str(tuple(getattr(a, "shape", (len(a),))))


def text(name: str, items: Sequence[Item]) -> str:
    """``Name(key=value, ...)`` on one line."""
    return f"{name}(" + ", ".join(f"{k}={v}" for k, v in items) + ")"


def table(name: str, items: Sequence[Item]) -> str:
    """The same as a small HTML table."""
    rows = "".join(f"<tr><th style='text-align:left'>{html.escape(k)}</th><td style='text-align:left'>"
                   f"{html.escape(v)}</td></tr>" for k, v in items)
    return f"<b>{html.escape(name)}</b><table>{rows}</table>"


class ShortRepr:
    """Mixin: ``__repr__`` and ``_repr_html_`` from ``_repr_items()``."""

    def _repr_items(self) -> Sequence[Item]:  # pragma: no cover - each result defines it
        raise NotImplementedError

    def __repr__(self) -> str:
        return text(type(self).__name__, self._repr_items())

    def _repr_html_(self) -> str:
        return table(type(self).__name__, self._repr_items())
