"""The package's layers, one subpackage each, lowest first: a module imports only its
own layer and those below (``tests/project/test_layers.py`` checks it). The table also keeps
the flat module paths of earlier releases working (``shoulderfire.montecarlo`` is
``shoulderfire.analyses.montecarlo``, the same module object), so scripts, pickles and
the docs' paths written before the layout do not break."""
from __future__ import annotations

import importlib
import importlib.abc
import importlib.machinery
import importlib.util
import sys
from typing import Any, Dict, Optional, Sequence, Tuple

#: Subpackage -> (what the layer is, its modules), lowest layer first.
LAYERS: Dict[str, Tuple[str, Tuple[str, ...]]] = {
    "util": ("shared utilities: errors, input checks, files, progress, sketches",
             ("errors", "validation", "_repr", "plausible", "_io", "progress", "parallel", "sketch", "tables",
              "extras")),
    "inputs": ("model inputs: parameters, the shooter's aim control, bursts, ammunition, distributions, targets, "
               "the bullet's flight and the errors at range",
               ("params", "control", "ammunition", "devices", "burst", "distributions", "target", "flight")),
    "metrics": ("outputs and statistics: the result schema, group statistics, hits per burst, the output registry",
                ("schema", "group", "hits", "outputs")),
    "solve": ("solving: simulate, simulate_batch and their results", ("results", "simulation")),
    "analyses": ("analyses: designs, sensitivity, Monte Carlo, calibration, optimisation, comparisons, exports",
                 ("doe", "sensitivity", "streaming", "montecarlo", "calibration", "optimization", "paper", "compare",
                  "export", "rangecard")),
    "plots": ("plots (matplotlib)", ("plotting",)),
    "command": ("the command line: its options table, scenario files, result records and commands",
                ("options", "config", "records", "termination", "cli")),
    "explorer": ("the interactive explorer: its controls and views, and the web app", ("state", "app")),
}
#: Module -> its subpackage.
HOME: Dict[str, str] = {m: pkg for pkg, (_, mods) in LAYERS.items() for m in mods}


class _FlatNames(importlib.abc.MetaPathFinder, importlib.abc.Loader):
    """Resolve ``shoulderfire.<module>`` to ``shoulderfire.<layer>.<module>``."""

    def find_spec(self, fullname: str, path: Optional[Sequence[str]] = None,
                  target: Any = None) -> Optional[importlib.machinery.ModuleSpec]:
        parent, _, name = fullname.rpartition(".")
        if parent != __package__ or name not in HOME:
            return None
        return importlib.util.spec_from_loader(fullname, self)

    def __init__(self) -> None:
        self._specs: Dict[str, Any] = {}

    def create_module(self, spec: importlib.machinery.ModuleSpec) -> Any:
        name = spec.name.rpartition(".")[2]
        module = importlib.import_module(f"{__package__}.{HOME[name]}.{name}")
        self._specs[module.__name__] = module.__spec__
        return module

    def exec_module(self, module: Any) -> None:
        # The import system stamped the alias's spec on the real module: put its own back.
        module.__spec__ = self._specs[module.__name__]


def install() -> None:
    """Serve the flat module names (once per interpreter)."""
    if not any(isinstance(f, _FlatNames) for f in sys.meta_path):
        sys.meta_path.append(_FlatNames())
