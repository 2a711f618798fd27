"""The hand-written _core.pyi matches the compiled module."""
import subprocess
import sys

import pytest


def test_stub_matches_extension():
    pytest.importorskip("mypy")
    proc = subprocess.run([sys.executable, "-m", "mypy.stubtest", "shoulderfire._core"],
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stdout + proc.stderr
