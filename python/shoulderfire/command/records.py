"""What made a result, in its file: the record every result carries (JSON ``inputs``, a
CSV file's first line, a Parquet file's metadata) and a comparison's record read back,
so that ``shoulderfire COMMAND --config RESULT`` repeats the run."""
from __future__ import annotations

import argparse
import json
import math
import os
from typing import Any, Dict, List, Optional, Sequence, Tuple

import numpy as np

from .. import _core
from . import config


def provenance(args: argparse.Namespace) -> Dict[str, Any]:
    """What made a run's result: the version, the command and every input as scenario
    tables (``inputs``; a comparison's ``inputs_of_cases`` and ``case_names``)."""
    scs = getattr(args, "scenarios", [])
    inputs = ({"inputs": scs[0].inputs()} if len(scs) == 1 else
              {"inputs_of_cases": [sc.inputs() for sc in scs], "case_names": getattr(args, "case_names", None)}
              if scs else {})
    return {"shoulderfire": {"version": _core.__version__, "command": args.command}, **inputs}


def csv_record_line(args: argparse.Namespace) -> str:
    """A CSV result file's first line: a comment holding :func:`provenance` as JSON
    (``pandas.read_csv(path, comment="#")`` skips it; ``--config FILE.csv`` reads it)."""
    return config.CSV_RECORD + json.dumps(jsonable(provenance(args)), separators=(",", ":")) + "\n"


def compare_result(path: str) -> tuple:
    """The case names and each case's tables of a ``compare --json`` result file."""
    import json

    from .config import ConfigError

    raw = open(path, "rb").read(config.MAX_BYTES + 1) if os.path.isfile(path) else None
    if raw is None:
        raise ConfigError(f"{path}: no such file")
    try:
        data = json.loads(raw.decode("utf-8-sig"))
    except (UnicodeDecodeError, ValueError):
        data = None
    if not isinstance(data, dict) or not isinstance(data.get("inputs_of_cases"), list):
        raise config.ConfigError(f"shoulderfire compare: --config takes a compare result file (--json), whose "
                         f"`inputs_of_cases` it replays; {path} is not one: give scenario files instead")
    tables = [config.check(config._infinities(t), f"{path}, case {i + 1}")
              for i, t in enumerate(data["inputs_of_cases"])]
    names = data.get("case_names") or data.get("cases") or [f"case {i + 1}" for i in range(len(tables))]
    if len(names) != len(tables) or len(tables) < 2:
        raise config.ConfigError(f"shoulderfire compare: {path} records {len(tables)} cases and {len(names)} names")
    return [str(n) for n in names], tables


def jsonable(obj: Any) -> Any:
    if isinstance(obj, dict):
        return {str(k): jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return jsonable(obj.tolist())
    if isinstance(obj, (np.floating, float)):
        # Strict JSON has no infinities: "inf" (a saturation that is off, say) reads back
        # through the config loader; NaN (no value) is null.
        if math.isinf(obj):
            return "inf" if obj > 0 else "-inf"
        return None if math.isnan(obj) else float(obj)
    if isinstance(obj, np.integer):
        return int(obj)
    return obj


def fit_estimates(paths: List[str], names: Optional[List[str]] = None, accept_flagged: Sequence[str] = ()
                  ) -> Tuple[Tuple[str, ...], Any, Any, Dict[str, List[str]]]:
    """The fitted values and their covariances of calibrate result files (--json), one
    per shooter: (names, estimates (m, k), covariances (m, k, k), the flagged fits admitted);
    ``names`` default to the fields every fit fitted (the offsets left out). A fit its file
    flags is refused unless ``accept_flagged`` names its path as given."""
    from .config import ConfigError

    fits = []
    for path in paths:
        try:
            with open(path, "rb") as fh:
                data = json.loads(fh.read(config.MAX_BYTES * 64).decode("utf-8-sig"))
        except OSError as exc:
            raise ConfigError(f"{path}: cannot read: {exc.strerror or exc}") from None
        except (UnicodeDecodeError, ValueError) as exc:
            raise ConfigError(f"{path}: not a JSON result file: {exc}") from None
        if not isinstance(data, dict) or data.get("shoulderfire", {}).get("command") != "calibrate" or \
                not {"values", "cov"} <= set(data):
            raise ConfigError(f"{path}: not a calibrate result file (shoulderfire calibrate --json)")
        fits.append((path, data))
    from ..analyses.population_fit import stack_estimates

    return stack_estimates(fits, names, accepted_paths(paths, accept_flagged))


def population_config(path: str) -> Dict[str, Any]:
    """The inputs of a ``population`` run from ``path``: a population file (--out) or result
    (--json) built from fits, whose provenance records them (each fit file must still hold
    what it held: its SHA-256 is checked), or a scenario file's [population] table."""
    from ..inputs.population import FORMAT

    try:
        with open(path, "rb") as fh:
            data = json.loads(fh.read(config.MAX_BYTES * 64).decode("utf-8-sig"))
    except (OSError, UnicodeDecodeError, ValueError):
        data = None  # not JSON: a scenario file (load says what is wrong with it)
    if not isinstance(data, dict):
        return dict(config.load(path, "population").get("population", {}))
    spec = data if data.get("format") == FORMAT else data.get("population")
    made = spec.get("provenance") if isinstance(spec, dict) else None
    if not isinstance(made, dict) or not isinstance(made.get("inputs"), dict):
        raise config.ConfigError(f"{path}: not a population built from fits with its inputs recorded (shoulderfire "
                                 "population --out or --json); give the fits, or a scenario file's [population] table")
    for fit in made.get("fits", []):
        now = file_digest(fit["source"]) if os.path.isfile(fit["source"]) else None
        if now is None or now["sha256"] != fit["sha256"]:
            raise config.ConfigError(f"{path}: its fit {fit['source']} is {'gone' if now is None else 'changed'} since "
                                     "the population was built: the replay would not be that population")
    return dict(made["inputs"])


def file_digest(path: str) -> Dict[str, str]:
    """A file as a result records it: its path and the SHA-256 of its bytes."""
    from ..util._io import sha256_of

    return {"source": path, "sha256": sha256_of(path)}


def accepted_paths(paths: Sequence[str], names: Sequence[str]) -> List[str]:
    """The fit files that ``names`` (--accept-flagged) admit: a name is a file's path as
    given, its file name or its stem; one that matches none is refused."""
    def spellings(p: str) -> Tuple[str, ...]:
        base = os.path.basename(p)
        return p, base, os.path.splitext(base)[0]

    for name in names:
        if not any(name in spellings(p) for p in paths):
            raise config.ConfigError(f"--accept-flagged {name}: no fit given is {name!r} (by path, file name or "
                                     f"stem); the fits: {', '.join(paths)}")
    return [p for p in paths if any(n in spellings(p) for n in names)]

