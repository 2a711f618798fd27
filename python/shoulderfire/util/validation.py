"""The one home of input checks shared by the Python layer (as scipy's
``integrate/_ivp/common.py`` is for its solvers). Every check raises
:class:`~shoulderfire.InputError` naming the argument: :class:`~shoulderfire.InputTypeError` (also
a TypeError) for a value of the wrong type, InputError for a value outside its domain.
"""
from __future__ import annotations

import math
import numbers
from typing import Any, Dict, Optional, Sequence, Tuple

import numpy as np

from .errors import InputError, InputTypeError

#: Largest integer the core takes (its counters are 64-bit).
INT64_MAX = 2**63 - 1


def real(name: str, value: Any, *, low: Optional[float] = None, positive: bool = False,
         allow_inf: bool = False) -> float:
    """A real number as float: finite (unless ``allow_inf``), > 0 with ``positive``,
    >= ``low`` when given."""
    if type(value) is float and math.isfinite(value) and (value > 0 or not positive) \
            and (low is None or value >= low):  # the common case, fast
        return value
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real):
        raise InputTypeError(f"`{name}` must be a real number, got {value!r} ({type(value).__name__})", field=name)
    try:
        out = float(value)
    except OverflowError:
        raise InputError(f"`{name}` = {value!r} is too large for a double-precision float", field=name) from None
    if positive and not (out > 0 and (allow_inf or math.isfinite(out))):
        raise InputError(f"`{name}` must be finite and > 0, got {out:.6g}", field=name)
    if low is not None and not (out >= low and (allow_inf or math.isfinite(out))):
        raise InputError(f"`{name}` must be finite and >= {low:g}, got {out:.6g}", field=name)
    if math.isnan(out) or (math.isinf(out) and not allow_inf):
        raise InputError(f"`{name}` must be finite, got {out:.6g}", field=name)
    return out


def integer(name: str, value: Any, *, low: int = 1, high: int = INT64_MAX, what: str = "") -> int:
    """An integer in [low, high] as int (numpy integers accepted, floats and bools not)."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Integral):
        raise InputTypeError(f"`{name}` must be an integer, got {value!r} ({type(value).__name__})", field=name)
    out = int(value)
    if not low <= out <= high:
        limit = f">= {low} and <= {high}" if high < INT64_MAX else f">= {low}"
        raise InputError(f"`{name}` must be an integer {limit}{what}, got {out}", field=name)
    return out


def threads(value: Any) -> Optional[int]:
    """Worker threads: None (all cores) or an integer in [1, MAX_THREADS]."""
    if value is None:
        return None
    from .. import _core

    return integer("threads", value, low=1, high=_core.MAX_THREADS, what=" (4 per CPU, at least 64)")


#: Largest target range (m): far past any small-arms range, small enough that
#: squared impact offsets (variances) cannot overflow.
MAX_RANGE_M = 1e6


def range_m(value: Any) -> float:
    """A target range (m): finite, > 0 and at most 1e6 m."""
    out = real("range_m", value, positive=True)
    if out > MAX_RANGE_M:
        raise InputError(f"`range_m` must be <= {MAX_RANGE_M:g} m, got {out:.6g}", field="range_m")
    return out


def bounded(name: str, value: Any, low: float, high: float, unit: str, *, open_low: bool = False) -> float:
    """A finite real in [low, high] (``(low, high]`` with ``open_low``), in ``unit``."""
    out = real(name, value)
    if not ((out > low) if open_low else (out >= low)) or out > high:
        left = "(" if open_low else "["
        raise InputError(f"`{name}` must be in {left}{low:g}, {high:g}] {unit}, got {out:.6g}", field=name)
    return out


def choice(name: str, value: Any, options: Sequence[str]) -> str:
    if not isinstance(value, str) or value not in options:
        raise InputError(f"`{name}` must be one of {tuple(options)}, got {value!r}", field=name)
    return value


def float_array(name: str, value: Any, ndim: int) -> np.ndarray:
    """A C-contiguous float64 array of rank ``ndim`` holding real numbers. A masked
    array with masked entries is refused (its mask would be lost silently)."""
    if isinstance(value, np.ma.MaskedArray):
        if np.ma.getmaskarray(value).any():
            raise InputError(f"`{name}` is a masked array with {int(np.ma.count_masked(value))} masked value(s); "
                             "the solver has no use for a mask: drop those rows, or fill them (.filled(...))",
                             field=name)
        value = np.ma.getdata(value)
    if isinstance(value, np.ndarray):
        arr = value
    else:
        try:
            arr = np.asarray(value)
        except (ValueError, TypeError, OverflowError) as exc:  # ragged or mixed sequences
            raise InputError(f"`{name}` cannot be read as a numeric array: {exc}", field=name) from None
    if arr.dtype.kind not in "fiu":
        raise InputError(f"`{name}` must hold real numbers, got dtype {arr.dtype}", field=name)
    if arr.ndim != ndim:
        raise InputError(f"`{name}` must be {ndim}-D, got shape {arr.shape}", field=name)
    return np.ascontiguousarray(arr, dtype=np.float64)


def path(name: str, value: Any) -> str:
    """A file path as str: a str or an ``os.PathLike`` (``pathlib.Path``), not empty.
    An integer is refused: ``open(0)`` would read a file descriptor (standard input)."""
    import os

    if isinstance(value, os.PathLike):
        value = os.fspath(value)
    if isinstance(value, bytes):
        value = os.fsdecode(value)
    if not isinstance(value, str):
        raise InputTypeError(f"`{name}` must be a file path (str or pathlib.Path), got {value!r} "
                             f"({type(value).__name__})", field=name)
    if not value.strip():
        raise InputError(f"`{name}` is an empty path; give a file name", field=name)
    return value


def flag(name: str, value: Any) -> bool:
    """A boolean: True or False (numpy's too). Strings such as "false" or "no", which
    Python counts as true, are refused rather than guessed."""
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    raise InputTypeError(f"`{name}` must be true or false, got {value!r} ({type(value).__name__})", field=name)


def bounds(name: str, value: Any) -> Tuple[float, float]:
    """A (low, high) pair of finite reals with low < high."""
    try:
        lo, hi = value
    except (TypeError, ValueError):
        raise InputError(f"`{name}` must be a (low, high) pair, got {value!r}", field=name) from None
    lo, hi = real(f"{name}[0]", lo), real(f"{name}[1]", hi)
    if not lo < hi:
        raise InputError(f"`{name}` needs low < high, got ({lo:.6g}, {hi:.6g})", field=name)
    if not math.isfinite(hi - lo):
        raise InputError(f"`{name}`: the width high - low overflows, got ({lo:.6g}, {hi:.6g})", field=name)
    return lo, hi


def relative_range(name: str, base: float, rel: float) -> Tuple[float, float]:
    """base x (1 -+ rel) as a sorted (low, high): a non-empty range inside the floats."""
    lo, hi = sorted((base * (1 - rel), base * (1 + rel)))
    if lo == hi:
        raise InputError(f"`{name}`: a fraction {rel:g} of the base value {base:g} gives an empty range; "
                         "give absolute bounds", field=name)
    if not (math.isfinite(lo) and math.isfinite(hi) and math.isfinite(hi - lo)):
        raise InputError(f"`{name}`: base {base:g} x (1 -+ {rel:g}) overflows the floating-point range", field=name)
    return lo, hi


#: Pitch stiffness and damping below which no human shoulder is (a tenth of the paper's
#: 55 N m/rad and 64.7 N m s/rad): what typing the paper's per-degree 0.96 and 1.13 as
#: radians gives.
def _human_minimum() -> Dict[str, Tuple[float, str]]:
    from .plausible import PLAUSIBLE

    return {n: (PLAUSIBLE[n].low, PLAUSIBLE[n].unit) for n in ("K2", "C2")}


HUMAN_MINIMUM = _human_minimum()


def check_human(values: Dict[str, Any], stacklevel: int = 3) -> None:
    """Warn (``ParameterWarning``) when K2 or C2 (scalars or columns, per radian) is below
    any human shoulder's, naming the per-degree remedy."""
    import warnings

    from .errors import ParameterWarning

    for name, (low, unit) in HUMAN_MINIMUM.items():
        if name not in values:
            continue
        if type(values[name]) is float and not values[name] < low:  # the common case, fast
            continue
        v = np.asarray(values[name], dtype=np.float64)
        small = v[np.isfinite(v) & (v < low)]
        if small.size:
            more = f" (and {small.size - 1} more rows)" if small.size > 1 else ""
            where = f"{name} = {small.flat[0]:g} {unit}{more}"
            warnings.warn(f"{where} is below any human shoulder's (>= {low:g} {unit}; the paper's is "
                          f"{10 * low:.0f}). The paper prints {name} per degree: give Params.from_paper({name}=...) "
                          f"or --per-degree for {small.flat[0]:g} {unit.replace('rad', 'deg')} "
                          f"(= {small.flat[0] * 180 / math.pi:.4g} {unit})", ParameterWarning, stacklevel=stacklevel)


def did_you_mean(word: str, choices: Sequence[str]) -> str:
    """"; did you mean 'X'?" for the choice closest to ``word`` (case-insensitive
    first: ``k1`` finds ``K1``), or "" when none is close."""
    import difflib

    folded = {c.lower(): c for c in choices}
    if word.lower() in folded:
        return f"; did you mean {folded[word.lower()]!r}?"
    close = difflib.get_close_matches(word, list(choices), n=1, cutoff=0.6)
    return f"; did you mean {close[0]!r}?" if close else ""


def checked_keywords(cls: Any) -> Any:
    """Class decorator for a dataclass: an unknown keyword in its constructor raises
    :class:`InputTypeError` (a TypeError) naming it with a did-you-mean and the fields,
    instead of Python's bare "unexpected keyword argument"."""
    import dataclasses
    import functools

    init = cls.__init__

    @functools.wraps(init)
    def __init__(self: Any, *args: Any, **kw: Any) -> None:
        fields = [f.name for f in dataclasses.fields(type(self)) if f.init]
        unknown = [k for k in kw if k not in fields]
        if unknown:
            hints = "".join(did_you_mean(k, fields) for k in unknown[:1])
            raise InputTypeError(f"{type(self).__name__}: unknown field(s) {unknown}{hints} (fields: "
                                 f"{', '.join(fields)})")
        if len(args) > len(fields):
            raise InputTypeError(f"{type(self).__name__} takes at most {len(fields)} positional values "
                                 f"({', '.join(fields)}), got {len(args)}")
        init(self, *args, **kw)

    cls.__init__ = __init__
    return cls


def memory_limit() -> int:
    """The bytes an analysis may hold at once: the machine's physical memory (or
    ``SHOULDERFIRE_MEMORY_LIMIT`` bytes, where set)."""
    import os

    env = os.environ.get("SHOULDERFIRE_MEMORY_LIMIT")
    if env:
        try:
            limit = float(env)
        except ValueError:
            limit = math.nan
        if not (math.isfinite(limit) and limit >= 1):
            raise InputError(f"the environment variable SHOULDERFIRE_MEMORY_LIMIT must be a number of bytes >= 1, "
                             f"got {env!r}", field="SHOULDERFIRE_MEMORY_LIMIT")
        return int(limit)
    try:
        return int(os.sysconf("SC_PHYS_PAGES")) * int(os.sysconf("SC_PAGE_SIZE"))
    except (ValueError, OSError, AttributeError):  # no sysconf (Windows): assume 16 GiB
        return 16 << 30


def check_memory(what: str, rows: int, bytes_per_row: int, hint: str) -> None:
    """Refuse, before any work, a request whose worst case (``rows`` x ``bytes_per_row``)
    exceeds :func:`memory_limit`: an :class:`InputTooLargeError` with the sizes and
    ``hint`` (what to do instead)."""
    from .errors import InputTooLargeError

    need = int(rows) * int(bytes_per_row)
    limit = memory_limit()
    if need > limit:
        raise InputTooLargeError(f"{what} would hold {int(rows):,} rows x {int(bytes_per_row)} bytes = "
                                 f"{_bytes(need)}, more than this machine's {_bytes(limit)} of memory; {hint}")


def _bytes(n: float) -> str:
    for unit in ("bytes", "KB", "MB", "GB", "TB", "PB"):
        if n < 1000 or unit == "PB":
            return f"{n:.3g} {unit}"
        n /= 1000
    return f"{n:.3g} PB"  # pragma: no cover
