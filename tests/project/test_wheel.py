"""The installed wheel against the source tree (issue 14). CI's wheel stage runs these with
SHOULDERFIRE_EXPECT_WHEEL set, beside its stated subset of the suite (.ci/run): what a
wheel can get wrong that a source tree cannot is what it holds, so that is checked file by
file here rather than by running every test twice."""
import hashlib
import importlib
import importlib.metadata
import os
import pkgutil
import subprocess
import sys
from pathlib import Path

import pytest

import shoulderfire as sf

SOURCE = Path(__file__).resolve().parents[2] / "python" / "shoulderfire"
INSTALLED = Path(sf.__file__).resolve().parent
in_wheel = pytest.mark.skipif(not os.environ.get("SHOULDERFIRE_EXPECT_WHEEL"),
                              reason="checks an installed wheel (CI's wheel stage sets SHOULDERFIRE_EXPECT_WHEEL)")


def _package_files(root: Path) -> dict:
    """Relative path -> SHA-256 of every file of the package under ``root``, less the
    compiled extension and Python's caches (what the wheel adds or the interpreter writes)."""
    out = {}
    for path in root.rglob("*"):
        rel = path.relative_to(root).as_posix()
        if path.is_file() and "__pycache__" not in rel and not rel.startswith("_core."):
            out[rel] = hashlib.sha256(path.read_bytes()).hexdigest()
    return out


def _tracked_source_files() -> dict:
    """The package's files as git tracks them (a build's own leftovers in the tree, such as
    an editable install's extension, are not the package's); every file where there is no git."""
    files = _package_files(SOURCE)
    try:
        listed = subprocess.run(["git", "ls-files", "."], cwd=SOURCE, capture_output=True, text=True, check=True)
    except (OSError, subprocess.CalledProcessError):
        return files
    tracked = set(listed.stdout.split())
    return {rel: digest for rel, digest in files.items() if rel in tracked}


@in_wheel
def test_the_wheel_holds_every_file_of_the_package_with_its_bytes_and_nothing_else():
    assert INSTALLED != SOURCE.resolve()
    source, installed = _tracked_source_files(), _package_files(INSTALLED)
    assert len(source) > 70 and "explorer/static/index.html" in source and "py.typed" in source
    assert sorted(set(source) - set(installed)) == [], "files the wheel lacks"
    assert sorted(set(installed) - set(source)) == [], "files the wheel has that the package does not"
    changed = sorted(rel for rel in source if source[rel] != installed[rel])
    assert changed == [], "files whose bytes differ from the source tree's"


@in_wheel
def test_the_wheel_is_the_stable_abis_without_the_test_hooks_and_installs_the_command():
    extension = Path(sf._core.__file__)
    assert extension.parent.resolve() == INSTALLED and extension.name == "_core.abi3.so"
    for hook in ("_scalar_cycle_solves", "_scalar_integrators", "_panic_for_tests"):
        assert not hasattr(sf._core, hook), f"the released wheel has no test hooks ({hook})"
    scripts = {e.name: e.value for e in importlib.metadata.entry_points(group="console_scripts")}
    assert scripts.get("shoulderfire") == "shoulderfire.command.cli:main"
    command = Path(sys.executable).parent / "shoulderfire"
    proc = subprocess.run([str(command), "--version"], capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0 and importlib.metadata.version("shoulderfire") in proc.stdout


def test_every_module_of_the_package_imports():
    # (`__main__` is the command, run by `python -m`, not imported)
    names = [m.name for m in pkgutil.walk_packages(sf.__path__, prefix="shoulderfire.")
             if m.name != "shoulderfire.__main__"]
    assert len(names) > 60 and "shoulderfire.explorer.app" in names
    for name in names:
        importlib.import_module(name)
