"""The layer contract, in Python and in Rust: each layer is a folder, no module uses a
layer above its own, and no import cycle. Python imports inside functions count too
(only ``if TYPE_CHECKING:`` blocks are left out). The two declared exceptions, both
imported inside a function: a result object draws itself through the plots layer
(``result.plot()``), and the command line's ``explore`` command starts the explorer, the
layer above it that builds its states through the scenario files' functions."""
import ast
import pathlib

PACKAGE = pathlib.Path(__file__).resolve().parents[2] / "python" / "shoulderfire"

#: The Python layers, lowest first: each a subpackage (its folder), a module may import
#: its own layer and those below. The package's own files sit at both ends.
LAYERS = ("util", "models", "inputs", "metrics", "solve", "analyses", "plots", "command", "explorer")
#: Top-level files: the extension below every layer, the package entry points above them all.
BELOW, ABOVE = ("_core",), ("__init__", "__main__")
#: Imported inside a function from any layer: a result's plot() method, and the explorer
#: that `shoulderfire explore` serves.
DRAWN_ON_CALL = {"plots.plotting", "explorer.app"}


def _name(path):
    """``layer.module`` of a file in a layer folder, ``module`` of a top-level file."""
    rel = path.relative_to(PACKAGE).with_suffix("")
    return ".".join(rel.parts)


def _rank(name):
    if name in BELOW:
        return -1
    if name in ABOVE or name == "":
        return len(LAYERS)
    return LAYERS.index(name.split(".")[0])


def _absolute(module):
    """The parts below the package of an absolute import of it (``shoulderfire.x.y``); None
    for other packages."""
    parts = module.split(".")
    return parts[1:] if parts[0] == "shoulderfire" else None


def _imports(path):
    """(module imported as ``layer.module``, inside a function?) for every import of the
    package's own modules by ``path``, relative or absolute."""
    found = []
    here = _name(path).split(".")[:-1]  # the file's package, as parts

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

        def visit_Import(self, node):  # `import shoulderfire.x.y`: absolute, the same contract
            for alias in node.names:
                parts = _absolute(alias.name)
                if parts:
                    found.append((".".join(parts), self.depth > 0))

        def visit_ImportFrom(self, node):
            if node.level == 0:  # absolute: only the package's own modules count
                mod = _absolute(node.module or "")
                if mod is None:
                    return
            else:
                base = here[: len(here) - (node.level - 1)]
                mod = base + (node.module.split(".") if node.module else [])
            for alias in node.names:
                target = mod if node.module and ".".join(mod) not in LAYERS else mod + [alias.name]
                if not node.module and alias.name in LAYERS:  # `from .. import analyses`? a package
                    target = mod + [alias.name]
                found.append((".".join(target), self.depth > 0))

    Visitor().visit(ast.parse(path.read_text()))
    return found


def _graph():
    return {_name(p): _imports(p) for p in PACKAGE.rglob("*.py") if p.name != "__init__.py" or p.parent == PACKAGE}


def test_every_module_is_in_a_layer_folder():
    folders = sorted(p.name for p in PACKAGE.iterdir() if p.is_dir() and not p.name.startswith((".", "__")))
    assert folders == sorted(LAYERS), "a layer folder is missing from LAYERS (or LAYERS names no folder)"
    flat = {_name(p) for p in PACKAGE.glob("*.py")}
    stray = sorted(flat - set(BELOW + ABOVE))
    assert not stray, f"modules outside a layer folder: {stray}"


def test_no_module_imports_a_layer_above_its_own():
    graph = _graph()
    upward = [(m, dep, "in a function" if lazy else "at the top") for m, deps in graph.items()
              for dep, lazy in deps if _rank(dep) > _rank(m) and not (lazy and dep in DRAWN_ON_CALL)]
    assert not upward, upward
    unknown = [(m, dep) for m, deps in graph.items() for dep, _ in deps if dep not in graph and dep != "_core"]
    assert not unknown, f"imports this test cannot place: {unknown}"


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


def test_every_module_has_one_name():
    """A module is reached by its layered path only (``shoulderfire.analyses.montecarlo``):
    the flat one of earlier drafts (``shoulderfire.montecarlo``) is not importable, and no
    source, test, benchmark or page of the docs writes it."""
    import importlib
    import re

    import pytest

    tree = {n.split(".")[1]: n for n in _graph() if "." in n}
    for flat in sorted(tree):
        with pytest.raises(ModuleNotFoundError):
            importlib.import_module(f"shoulderfire.{flat}")
    written = re.compile(r"\bshoulderfire\.(" + "|".join(map(re.escape, tree)) + r")\b(?!\.(py|toml)\b)")
    root = PACKAGE.parents[1]
    files = [p for d in ("python", "tests", "benches", "docs", "rust") for p in (root / d).rglob("*")
             if p.suffix in (".py", ".pyi", ".md", ".toml", ".rs", ".html", ".js") and "_build" not in p.parts]
    # Not CHANGELOG.md: it says what moved.
    files += [root / n for n in ("README.md", "CONTRIBUTING.md", "pyproject.toml")]
    found = [f"{p.relative_to(root)}:{i}: {m.group(0)}" for p in files
             for i, line in enumerate(p.read_text().splitlines(), 1) for m in written.finditer(line)
             if p != pathlib.Path(__file__).resolve()]
    assert not found, found


# ------------------------------------------------------------------ Rust

RUST = PACKAGE.parent.parent / "rust"
#: The Rust layers, lowest first: each a folder (error.rs is shared by all).
RUST_LAYERS = ("error", "method", "models", "observe", "impact", "solve", "binding")


def _rust_modules():
    """``layer::module`` -> (layer, path) for every module file under rust/ (names repeat
    across layers: models::burst, binding::burst)."""
    mods = {"error": ("error", RUST / "error.rs")}
    for layer in RUST_LAYERS[1:]:
        for path in (RUST / layer).glob("*.rs"):
            if path.stem != "mod":
                mods[f"{layer}::{path.stem}"] = (layer, path)
    return mods


def _rust_uses(path):
    """The crate modules a Rust file uses in code: ``crate::layer::module`` (a module has
    that one path), ``crate::error``; comments left out. A path this cannot place (a
    module re-exported at the root, ``crate::rk``) fails the test; root macros are left out."""
    import re

    code = "\n".join(line.split("//")[0] for line in path.read_text().splitlines())
    uses = set()
    for head, tail, bang in re.findall(r"crate::([a-z_]+)(?:::([a-z_]+))?(!?)", code):
        if bang and not tail:  # a macro exported at the root (`crate::lane_coeffs!`)
            continue
        if head == "error":
            uses.add("error")
        elif head in RUST_LAYERS and tail:
            uses.add(f"{head}::{tail}")
        else:
            raise AssertionError(f"{path.name}: crate::{head}{'::' + tail if tail else ''} is not a layered path")
    return uses


def test_every_rust_module_is_in_a_layer_folder():
    flat = sorted(p.name for p in RUST.glob("*.rs") if p.name not in ("lib.rs", "error.rs"))
    assert not flat, f"modules outside a layer folder: {flat}"


def test_no_rust_module_uses_a_layer_above_its_own():
    mods = _rust_modules()
    rank = {layer: i for i, layer in enumerate(RUST_LAYERS)}
    upward = [(m, dep) for m, (layer, path) in mods.items() for dep in _rust_uses(path)
              if dep in mods and rank[mods[dep][0]] > rank[layer]]
    assert not upward, upward
    unknown = sorted({dep for _, path in mods.values() for dep in _rust_uses(path)} - set(mods))
    assert not unknown, f"uses this test cannot place: {unknown}"
    # Within a layer, no cycle either.
    _assert_acyclic({m: {d for d in _rust_uses(p) if d in mods and d != m} for m, (_, p) in mods.items()})


def test_the_tests_mirror_the_source_tree():
    """tests/<layer>/ holds the tests of python/shoulderfire/<layer>/, so whoever changes a
    module sees which tests cover it; besides them only project/ (the whole project),
    support/ (reference models and helpers, no tests) and rust/ (cargo's)."""
    tests = PACKAGE.parents[1] / "tests"
    folders = {p.name for p in tests.iterdir() if p.is_dir() and not p.name.startswith((".", "__"))}
    assert folders == set(LAYERS) | {"project", "support", "rust"}
    for layer in LAYERS:
        assert list((tests / layer).glob("test_*.py")), f"no tests for the {layer} layer"
    assert not list(tests.glob("test_*.py")), "a test outside the mirrored folders"
    assert not list((tests / "support").glob("test_*.py"))
    rust_tests = {p.name for p in (tests / "rust").glob("*.rs")}
    cargo = (PACKAGE.parents[1] / "Cargo.toml").read_text()
    assert all(f'path = "tests/rust/{name}"' in cargo for name in rust_tests), "a Rust test cargo does not run"
