"""Tables of measured series: CSV files whose header names each column and its unit."""
from __future__ import annotations

import csv
import re
from typing import Dict, Mapping, Optional

import numpy as np

from .errors import InputError


def read_unit_csv(path: str, units: Mapping[str, Mapping[str, float]],
                  unit_required: bool = False, given: Optional[Mapping[str, str]] = None) -> Dict[str, np.ndarray]:
    """Read the columns of a CSV file whose header names each column and its unit,
    e.g. ``t (ms), recoil (mm)``, as SI arrays. ``units`` maps each allowed column name
    to its units and their factors to SI; a column without a unit is in the first unit
    listed, or an error with ``unit_required`` unless ``given`` names it: ``{"t": "ms"}``.
    An unknown column or unit, a column given twice, a unit given both ways, a ragged
    row or a non-number is an InputError naming the file."""
    given = dict(given or {})
    from .validation import path as check_path

    path = check_path("path", path)
    try:
        # utf-8-sig: a byte-order mark (spreadsheets write one) is read as no mark.
        with open(path, newline="", encoding="utf-8-sig") as fh:
            rows = list(csv.reader(fh))
    except OSError as exc:
        raise InputError(f"{path}: cannot read: {exc.strerror}") from None
    except UnicodeDecodeError as exc:
        raise InputError(f"{path}: not a UTF-8 text file ({exc.reason} at byte {exc.start})") from None
    except csv.Error as exc:
        raise InputError(f"{path}: not a CSV file: {exc}") from None
    if len(rows) < 2:
        raise InputError(f"{path}: needs a header and at least one data row")
    out: Dict[str, np.ndarray] = {}
    cols: list = []
    unitless = []
    for head in rows[0]:
        m = re.fullmatch(r"\s*([A-Za-z_]+)\s*(?:[\(\[]\s*([^\)\]]+?)\s*[\)\]])?\s*", head)
        if not m or m.group(1) not in units:
            raise InputError(
                f"{path}: column {head!r}: expected one of {list(units)} with an optional unit, e.g. 't (ms)'")
        name = m.group(1)
        if m.group(2) and name in given:
            raise InputError(f"{path}: column {head!r} states its unit in the header; do not give it in `units` too")
        if unit_required and not m.group(2) and name not in given:
            unitless.append(name)
            continue
        unit = m.group(2) or given.get(name) or next(iter(units[name]))
        if unit not in units[name]:
            raise InputError(f"{path}: column {head!r}: unit must be one of {list(units[name])}")
        if any(name == seen for seen, _ in cols):
            raise InputError(f"{path}: column {head!r}: a second column for {name!r}; give each channel once")
        cols.append((name, units[name][unit]))
    if unitless:  # every column without a unit at once, not one per run
        need = "; ".join(f"{n}: one of {list(units[n])}" for n in unitless)
        raise InputError(f"{path}: column(s) {unitless} need their unit ({need}): in the header, e.g. "
                         f"'{unitless[0]} ({next(iter(units[unitless[0]]))})', or given (API units={{...}}, CLI "
                         f"--units {','.join(f'{n}=...' for n in unitless)})")
    values_rows = []
    for i, r in enumerate(rows[1:], start=2):
        if not r:
            continue
        try:
            values_rows.append([float(v) for v in r])
        except ValueError:
            bad = next(v for v in r if not _is_number(v))
            raise InputError(f"{path}: line {i}: {bad!r} is not a number") from None
    values = np.array(values_rows, dtype=np.float64)
    extra = sorted(set(given) - {n for n, _ in cols})
    if extra:
        raise InputError(f"{path}: `units` names {extra}, which are not columns of the file")
    if values.ndim != 2 or values.shape[1] != len(cols):
        raise InputError(f"{path}: every row needs {len(cols)} values")
    for j, (name, factor) in enumerate(cols):
        out[name] = values[:, j] * factor
    return out


def _is_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True
