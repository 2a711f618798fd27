"""File output that follows the rules of well-kept tools.

- ``-`` means standard output.
- A symbolic link is written through: its target is replaced, the link stays.
- Something that is not a regular file (a terminal, a pipe, ``/dev/null``, a
  ``/dev/fd/N`` or ``/proc/self/fd/N`` alias, a process substitution) is written
  directly, never replaced.
- A regular file (or a new one) is written atomically: into a temporary file beside
  it, then renamed into place, keeping an existing file's mode. An interrupted run
  leaves the old file intact. Temporary files carry the writer's pid, and ones left
  by a process that no longer exists (a SIGKILL) are removed on the next write.
"""
from __future__ import annotations

import contextlib
import glob
import os
import stat
import sys
from typing import IO, Iterator, Optional, Sequence, Tuple

from .errors import InputError

_TMP_TAG = ".shoulderfire-tmp-"


def _is_fd_alias(path: str) -> bool:
    parts = os.path.abspath(path).split(os.sep)
    return parts[1:2] == ["dev"] and parts[2:3] in (["fd"], ["stdout"], ["stderr"]) or \
        parts[1:2] == ["proc"] and "fd" in parts[2:4]


def resolve(path: str) -> str:
    """The path to write for ``path``: symlinks followed to their target."""
    return os.path.realpath(path) if os.path.islink(path) and not _is_fd_alias(path) else path


def writes_directly(path: str) -> bool:
    """True for ``-`` and for existing targets that are not regular files."""
    if path == "-" or _is_fd_alias(path):
        return True
    try:
        return not stat.S_ISREG(os.stat(path).st_mode)
    except FileNotFoundError:
        return False


def check_writable(path: str, what: str = "output") -> None:
    """Fail before any work if ``path`` cannot be written: its folder must exist and
    be writable (or the target is stdout, a device or a pipe). Never shows temp names."""
    if path != "-" and os.path.isdir(path):
        raise InputError(f"{what} {path!r} is a directory; give a file name")
    if writes_directly(path):
        return
    target = resolve(path)
    folder = os.path.dirname(os.path.abspath(target)) or "."
    if os.path.isdir(target):
        raise InputError(f"{what} {path!r} is a directory")
    if not os.path.isdir(folder):
        raise InputError(f"{what} {path!r}: the folder {folder!r} does not exist")
    if not os.access(folder, os.W_OK | os.X_OK):
        raise InputError(f"{what} {path!r}: the folder {folder!r} is not writable")
    if os.path.exists(target) and not os.access(target, os.W_OK):
        raise InputError(f"{what} {path!r} is not writable")


def same_file(a: str, b: str) -> bool:
    """True when paths ``a`` and ``b`` name one file (through links, ``..`` and hard
    links), existing or not."""
    if a == "-" or b == "-":
        return a == b
    ra, rb = os.path.realpath(a), os.path.realpath(b)
    if ra == rb:
        return True
    try:
        return os.path.samefile(ra, rb)
    except OSError:
        return False


def check_outputs(outputs: Sequence[Tuple[str, Optional[str]]],
                  inputs: Sequence[Tuple[str, Optional[str]]] = ()) -> None:
    """The one rule for every output of a run, checked before any work: each path
    ``(what, path)`` given (``None``: not asked for) is not empty, not a directory, not
    one of the run's ``inputs`` (a scenario file, measured data, a pressure curve) and
    not another output of the same run (standard output, ``-``, counts once too)."""
    given = [(what, p) for what, p in outputs if p is not None]
    for what, p in given:
        if not isinstance(p, str) or not p.strip():
            raise InputError(f"{what}: an empty path; give a file name (or '-' for standard output)")
        if p != "-":
            check_writable(p, what)
    for what, p in given:
        for in_what, q in inputs:
            if q is not None and isinstance(q, str) and q.strip() and same_file(p, q):
                raise InputError(f"{what} {p!r} is the input {in_what} {q!r}: writing it would destroy the input; "
                                 "choose another output path")
    for i, (what, p) in enumerate(given):
        for other, q in given[:i]:
            if same_file(p, q) and not writes_directly(p) or (p == q == "-"):
                where = "standard output" if p == "-" else repr(p)
                raise InputError(f"{other} and {what} both write to {where}: the first would be lost; give each "
                                 "output its own path")


def _pid_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def _remove_stale_temps(target: str) -> None:
    folder, name = os.path.split(os.path.abspath(target))
    for tmp in glob.glob(os.path.join(glob.escape(folder), f".{glob.escape(name)}{_TMP_TAG}*")):
        pid_text = tmp.rsplit(_TMP_TAG, 1)[1].split(".", 1)[0]
        if pid_text.isdigit() and int(pid_text) != os.getpid() and not _pid_alive(int(pid_text)):
            with contextlib.suppress(OSError):
                os.unlink(tmp)


@contextlib.contextmanager
def atomic_path(path: str) -> Iterator[str]:
    """Yield the path to write for ``path``: itself for stdout aliases, devices and
    pipes, else a temporary file beside the (symlink-resolved) target that replaces
    it on success and is removed on failure."""
    if writes_directly(path):
        yield "/dev/stdout" if path == "-" else path
        return
    target = resolve(path)
    _remove_stale_temps(target)
    folder, name = os.path.split(os.path.abspath(target))
    suffix = os.path.splitext(name)[1]
    tmp = os.path.join(folder, f".{name}{_TMP_TAG}{os.getpid()}{suffix}")
    try:
        mode = stat.S_IMODE(os.stat(target).st_mode)
    except FileNotFoundError:
        umask = os.umask(0)
        os.umask(umask)
        mode = 0o666 & ~umask
    try:
        yield tmp
        os.chmod(tmp, mode)
        os.replace(tmp, target)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)


@contextlib.contextmanager
def open_text(path: str) -> Iterator[IO[str]]:
    """A text stream for ``path`` under the rules above (``-``: stdout, left open)."""
    if path == "-":
        yield sys.stdout
        sys.stdout.flush()
        return
    with atomic_path(path) as real_path:
        with open(real_path, "w") as fh:
            yield fh


def sha256_of(path: str) -> str:
    """The SHA-256 (hex) of a file's bytes: what a result records of an input it read, so
    that a replay can tell the file has changed since."""
    import hashlib

    with open(path, "rb") as fh:
        return hashlib.sha256(fh.read()).hexdigest()


def write_text(path: str, text: str) -> None:
    with open_text(path) as fh:
        fh.write(text)
