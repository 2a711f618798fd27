"""Helpers of the robustness tests: run Python or the CLI in a subprocess under an
address-space limit, so that an abort (a failed allocation, a Rust abort) shows as a
failure rather than a crash of the test run, and check one-line errors."""
import contextlib
import os
import signal
import subprocess
import sys
import textwrap
import threading
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ENV = {**os.environ, "PYTHONUNBUFFERED": "1"}
# An address-space limit: an allocation that cannot succeed fails at once instead
# of swapping, so an abort on allocation failure would show (exit -6 / 134).
LIMIT = 8 * 2**30


def _limited():
    import resource

    resource.setrlimit(resource.RLIMIT_AS, (LIMIT, LIMIT))


def run_python(code, timeout=120, limit=True):
    return subprocess.run([sys.executable, "-c", textwrap.dedent(code)], capture_output=True, text=True,
                          timeout=timeout, env=ENV, cwd=HERE, preexec_fn=_limited if limit else None)


def run_cli(*args, timeout=120, cwd=HERE):
    return subprocess.run([sys.executable, "-m", "shoulderfire", *args], capture_output=True, text=True,
                          timeout=timeout, env=ENV, cwd=cwd, preexec_fn=_limited)


def assert_one_line_error(proc, code=2):
    assert proc.returncode == code, (proc.returncode, proc.stderr)
    assert "Traceback" not in proc.stderr, proc.stderr
    # Plausibility warnings may come before it (one line each); the error itself is one line.
    lines = [ln for ln in proc.stderr.splitlines() if ln.strip() and not ln.startswith("shoulderfire: warning:")]
    assert len(lines) == 1, proc.stderr
    assert ".shoulderfire-tmp" not in proc.stderr
    return lines[0]


class _Signal:
    """When the helper's SIGINT was due and when it was sent (time.perf_counter(), s)."""

    def __init__(self, seconds):
        self.due = time.perf_counter() + seconds
        self.sent = None

    def held_back(self):
        """Seconds the signal waited past its time for the GIL: a solve that kept the GIL
        would hold it back to its end (and then see it at once)."""
        assert self.sent is not None, "the SIGINT was never sent"
        return self.sent - self.due

    def seconds_since(self):
        """Seconds from the signal to now: how late the code under test saw it."""
        assert self.sent is not None, "the SIGINT was never sent"
        return time.perf_counter() - self.sent


@contextlib.contextmanager
def ctrl_c_after(seconds):
    """SIGINT to this process after `seconds` (s), as a user's Ctrl-C, while the block runs;
    yields a record of when it was sent. The timer thread needs the GIL to send it: a test
    checks both that the signal was not held back (the code under test let go of the GIL)
    and, counted from the signal, how late it was seen.
    Python's own handler is installed for it: a test runner's worker (pytest-xdist) ignores
    SIGINT, and an ignored signal would never reach the code under test."""
    record = _Signal(seconds)

    def send():
        record.sent = time.perf_counter()
        os.kill(os.getpid(), signal.SIGINT)

    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    timer = threading.Timer(seconds, send)
    timer.start()
    try:
        yield record
    finally:
        timer.join()
        signal.signal(signal.SIGINT, previous)
