"""The files the stack writes appear whole or not at all (no ROS import): the one
implementation of an atomic write, used for the controller's state file, the sweeps' run
files, tables and figures, the demo's summary and the bags' metadata."""

from __future__ import annotations

import os
import string
import tempfile
import time
from contextlib import contextmanager
from pathlib import Path

TEMP_SUFFIX = ".tmp"
_RANDOM = set(string.ascii_lowercase + string.digits + "_")  # (what mkstemp's names use)


@contextmanager
def atomic_file(path: str | os.PathLike, mode: str = "wb", follow_symlinks: bool = True):
    """A file that appears at `path` whole or not at all, yielded open for writing: it is
    written to a temporary file in the target's folder (`<name>.<8 random>.tmp`, see
    clean_temps), synced, given the mode a new file gets (0666 less the umask: 0644 under
    umask 022, 0600 under 077) and renamed over the target at the end. A symlink at
    `path` is followed (its target replaced: a state file the user linked) or, with
    follow_symlinks=False, replaced itself (a file of ours: nothing outside is written
    through a link we did not make). An error or Ctrl-C mid-write leaves the old file (if
    any) and no temporary one. Raises OSError (nothing replaced) if it cannot be written;
    IsADirectoryError if `path` is a directory."""
    target = Path(os.path.realpath(path)) if follow_symlinks else \
        Path(os.path.abspath(path))
    if target.is_dir():
        raise IsADirectoryError(21, "is a directory", str(path))
    target.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=target.parent, prefix=target.name + ".",
                               suffix=TEMP_SUFFIX)
    try:
        with os.fdopen(fd, mode) as f:
            yield f
            f.flush()
            os.fsync(f.fileno())
        os.chmod(tmp, 0o666 & ~umask())
        os.replace(tmp, target)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def umask() -> int:
    """The process's umask, read without changing it (/proc; else set and put back)."""
    try:
        with open("/proc/self/status") as f:
            for line in f:
                if line.startswith("Umask:"):
                    return int(line.split()[1], 8)
    except (OSError, ValueError, IndexError):
        pass
    old = os.umask(0o022)
    os.umask(old)
    return old


def is_temp_of(candidate: Path, target: Path) -> bool:
    """Is `candidate` a temporary file atomic_file made for `target`? Matched literally
    (a target name with * or ? in it matches nothing else)."""
    name, stem = candidate.name, target.name + "."
    if not (name.startswith(stem) and name.endswith(TEMP_SUFFIX)):
        return False
    middle = name[len(stem):-len(TEMP_SUFFIX)]
    return len(middle) == 8 and set(middle) <= _RANDOM


def clean_temps(path: str | os.PathLike, older_than: float = 10.0) -> list[Path]:
    """Remove the temporary files an interrupted atomic write left beside `path`: its own
    only (matched literally), and only those untouched for `older_than` s (a write in
    progress - another process saving the same file - is left alone)."""
    target = Path(os.path.realpath(path))
    if not target.parent.is_dir():
        return []
    removed, now = [], time.time()
    for p in target.parent.iterdir():
        try:
            if is_temp_of(p, target) and p.is_file() and not p.is_symlink() \
                    and now - p.stat().st_mtime >= older_than:
                p.unlink(missing_ok=True)
                removed.append(p)
        except OSError:
            continue
    return removed
