import os
import sys

# The tests mirror the package: tests/<layer>/ holds the tests of python/shoulderfire/<layer>/
# (tests/project/ those of the whole project, tests/rust/ cargo's). The independent
# reference models and the subprocess helpers live in tests/support/.
sys.path.insert(0, os.path.dirname(__file__))
sys.path.insert(0, os.path.join(os.path.dirname(__file__), "support"))

# CI's wheel job runs this suite against the installed wheel: make sure it is that one,
# not a source tree or an editable build.
if os.environ.get("SHOULDERFIRE_EXPECT_WHEEL"):
    import shoulderfire

    where = os.path.realpath(shoulderfire.__file__)
    if not where.startswith(os.path.realpath(os.environ["SHOULDERFIRE_EXPECT_WHEEL"])):
        raise RuntimeError(f"expected shoulderfire from {os.environ['SHOULDERFIRE_EXPECT_WHEEL']}, got {where}")


def shoulderfire_cli(*argv, timeout=180, cwd=None, stdin=None):
    """`shoulderfire ARGV` as a user runs it (a subprocess): (exit code, stdout, stderr)."""
    import subprocess

    env = {**os.environ, "PYTHONWARNINGS": ""}
    env.pop("SHOULDERFIRE_DEBUG", None)
    proc = subprocess.run([sys.executable, "-m", "shoulderfire", *map(str, argv)], capture_output=True, text=True,
                          timeout=timeout, env=env, cwd=cwd, stdin=subprocess.DEVNULL if stdin is None else stdin)
    return proc.returncode, proc.stdout, proc.stderr


def error_line(stderr):
    """The one error line of a failed command (plausibility warnings may precede it)."""
    lines = [ln for ln in stderr.splitlines() if ln.strip() and not ln.startswith("shoulderfire: warning:")]
    assert len(lines) == 1 and "Traceback" not in stderr, stderr
    return lines[0]
