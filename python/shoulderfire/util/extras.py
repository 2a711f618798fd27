"""How to install an optional extra, said the way that works for this installation.

``pip install "shoulderfire[ballistics]"`` finds nothing before the package is published.
pip records where a package came from (PEP 610, ``direct_url.json``): a source checkout
(``pip install .``, editable or not) or a wheel file. The hint names that source, so it
can be pasted as it is.
"""
from __future__ import annotations

import functools
import json
from urllib.parse import unquote, urlparse

__all__ = ["install_hint"]


@functools.lru_cache(maxsize=1)
def _source() -> str:
    """What ``pip install`` takes to reinstall this package: its checkout or wheel, else its name."""
    try:
        from importlib.metadata import PackageNotFoundError, distribution

        text = distribution("shoulderfire").read_text("direct_url.json")
    except (ImportError, PackageNotFoundError, OSError):
        text = None
    if text:
        try:
            url = json.loads(text).get("url", "")
        except ValueError:
            url = ""
        parsed = urlparse(url)
        if parsed.scheme == "file" and parsed.path:
            return unquote(parsed.path)
    return "shoulderfire"


def install_hint(extra: str) -> str:
    """``pip install "SOURCE[extra]"`` for this installation (a source checkout's path,
    a wheel file's path, or the package's name)."""
    return f'pip install "{_source()}[{extra}]"'
