"""The hand-written _core.pyi matches the compiled module."""
import pathlib
import subprocess
import sys

import pytest


def test_stub_matches_extension():
    pytest.importorskip("mypy")
    allow = pathlib.Path(__file__).with_name("stubtest_allowlist.txt")
    proc = subprocess.run([sys.executable, "-m", "mypy.stubtest", "shoulderfire._core", "--allowlist", str(allow),
                           "--ignore-unused-allowlist"], capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stdout + proc.stderr
