"""The Python layer contract: no module imports a layer above its own, and no import
cycle, counting imports inside functions too (only ``if TYPE_CHECKING:`` blocks are
left out). The one declared exception: a result object draws itself through the plots
layer (``result.plot()``), importing ``plotting`` inside the method."""
import ast
import pathlib

PACKAGE = pathlib.Path(__file__).resolve().parent.parent / "python" / "shoulderfire"

#: The layers, lowest first; a module may import its own layer and those below.
LAYERS = {
    "shared utilities": ("_core", "errors", "_repr", "plausible", "validation", "_io", "progress", "parallel",
                         "sketch", "tables"),
    "model inputs": ("params", "ammunition", "burst", "distributions", "target"),
    "outputs and statistics": ("group", "outputs"),
    "solve": ("simulation",),
    "analyses": ("doe", "sensitivity", "montecarlo", "calibration", "optimization", "paper", "compare", "export"),
    "plots": ("plotting",),
    "command line and package": ("options", "config", "cli", "__main__", "__init__"),
}
RANK = {m: i for i, mods in enumerate(LAYERS.values()) for m in mods}
#: Imported inside a function from any layer: a result's plot() method.
DRAWN_ON_CALL = {"plotting"}


def _imports(path):
    """(module imported, inside a function?) for every relative import of ``path``."""
    found = []

    class Visitor(ast.NodeVisitor):
        depth = 0

        def visit_If(self, node):
            if "TYPE_CHECKING" not in ast.unparse(node.test):
                self.generic_visit(node)

        def visit_FunctionDef(self, node):
            self.depth += 1
            self.generic_visit(node)
            self.depth -= 1

        visit_AsyncFunctionDef = visit_FunctionDef

        def visit_ImportFrom(self, node):
            if node.level == 1:
                names = [node.module.split(".")[0]] if node.module else [a.name for a in node.names]
                found.extend((n, self.depth > 0) for n in names)

    Visitor().visit(ast.parse(path.read_text()))
    return found


def _graph():
    return {p.stem: _imports(p) for p in PACKAGE.glob("*.py")}


def test_every_module_has_a_layer():
    assert set(_graph()) | {"_core"} == set(RANK), "a new module needs its layer in LAYERS"


def test_no_module_imports_a_layer_above_its_own():
    upward = [(m, dep, "in a function" if lazy else "at the top") for m, deps in _graph().items()
              for dep, lazy in deps if RANK[dep] > RANK[m] and not (lazy and dep in DRAWN_ON_CALL)]
    assert not upward, upward


def _assert_acyclic(graph):
    """No cycle in ``graph`` (module -> the modules it uses); the first one found is named."""
    state = {}

    def visit(m, path):
        state[m] = "open"
        for d in graph.get(m, ()):
            if state.get(d) == "open":
                raise AssertionError(f"cycle: {' -> '.join(path[path.index(d):] + [d])}")
            if d not in state:
                visit(d, path + [d])
        state[m] = "done"

    for m in graph:
        if m not in state:
            visit(m, [m])


def test_there_is_no_import_cycle():
    _assert_acyclic({m: {d for d, _ in deps} for m, deps in _graph().items()})


# ------------------------------------------------------------------ Rust

RUST = PACKAGE.parent.parent / "rust"
#: The Rust layers, lowest first: each a folder (error.rs is shared by all).
RUST_LAYERS = ("error", "method", "models", "solve", "binding")


def _rust_modules():
    """module name -> (layer, path) for every module file under rust/."""
    mods = {"error": ("error", RUST / "error.rs")}
    for layer in RUST_LAYERS[1:]:
        for path in (RUST / layer).glob("*.rs"):
            if path.stem != "mod":
                mods[path.stem] = (layer, path)
    return mods


def _rust_uses(path):
    """The crate modules a Rust file uses in code (``crate::name``; comments left out)."""
    import re

    code = "\n".join(line.split("//")[0] for line in path.read_text().splitlines())
    return set(re.findall(r"crate::([a-z_]+)", code))


def test_every_rust_module_is_in_a_layer_folder():
    flat = sorted(p.name for p in RUST.glob("*.rs") if p.name not in ("lib.rs", "error.rs"))
    assert not flat, f"modules outside a layer folder: {flat}"


def test_no_rust_module_uses_a_layer_above_its_own():
    mods = _rust_modules()
    rank = {layer: i for i, layer in enumerate(RUST_LAYERS)}
    upward = [(m, dep) for m, (layer, path) in mods.items() for dep in _rust_uses(path)
              if dep in mods and rank[mods[dep][0]] > rank[layer]]
    assert not upward, upward
    # Within a layer, no cycle either.
    _assert_acyclic({m: {d for d in _rust_uses(p) if d in mods and d != m} for m, (_, p) in mods.items()})
