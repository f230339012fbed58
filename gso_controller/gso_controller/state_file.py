"""The controller's learned state on disk (no ROS import).

A state file is an uncompressed npz with two entries, `state.npy` (the flat
state vector of the kernel, float64) and `meta.npy` (a JSON string: format, n,
m, params, counters). This module never destroys a file the controller did not
write, and never allocates before it has checked the sizes:

- `read(path)` classifies what is there: `NotOurs` (a directory, a FIFO, a file
  that is not an npz of ours - left untouched, the node refuses to start),
  `Damaged` (ours or empty, but unreadable: truncated, crafted metadata, wrong
  sizes - moved aside by `quarantine`, numbered `.corrupt.N`, never replaced);
- `write(path, ...)` is atomic (gso_msgs_py.files.atomic_file: temporary file in the
  target's folder, fsync, rename), follows a symlink to its target, and raises OSError
  on failure;
- `clean_temps(path)` removes the temporary files of an interrupted save (its own only,
  matched literally).
"""

from __future__ import annotations

import json
import os
import stat
import zipfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.lib import format as npy_format

from gso_msgs_py.files import atomic_file, clean_temps  # noqa: F401  (the state file's)

# the file format of each controller kind (homeokinesis.CONTROLLERS)
FORMATS = {"homeokinetic": "gso_homeokinetic_state/1",
           "invertmotornstep": "gso_invertmotornstep_state/1"}
FORMAT = FORMATS["homeokinetic"]
ENTRIES = ("state.npy", "meta.npy")
META_KEYS = {"format", "n", "m", "params", "counters"}
MAX_SIZE = 1000  # sensors or motors: the node's parameter range
MAX_META_BYTES = 1 << 16
ZIP_MAGIC = b"PK\x03\x04"


class NotOurs(ValueError):
    """The path holds something the controller did not write: left untouched."""


class Damaged(ValueError):
    """A state file of ours (or an empty file) that cannot be used."""


@dataclass
class Saved:
    n: int
    m: int
    params: dict
    counters: dict
    state: np.ndarray
    kind: str = "homeokinetic"  # the controller that wrote it


def _looks_ours(head: bytes) -> bool:
    """First local zip header names one of our entries (np.savez writes state first).
    A zip cut off before its first entry's name is taken as ours (truncated): moving
    it aside as .corrupt.N keeps it, and no other program's file is that short."""
    if not head.startswith(ZIP_MAGIC):
        return False
    if len(head) < 30 + len(ENTRIES[0]):
        return True
    name_len = int.from_bytes(head[26:28], "little")
    return head[30:30 + name_len].decode("ascii", "replace") in ENTRIES


def classify(path: str | os.PathLike) -> str:
    """'missing', 'empty' or 'ours'; raises NotOurs for anything else."""
    p = Path(path)
    try:
        st = p.stat()
    except (FileNotFoundError, NotADirectoryError):  # (a parent that is a file: no file)
        return "missing"
    if not stat.S_ISREG(st.st_mode):
        kind = "a directory" if stat.S_ISDIR(st.st_mode) else "not a regular file"
        raise NotOurs(f"{p} is {kind}")
    if st.st_size == 0:
        return "empty"
    with open(p, "rb") as f:  # PermissionError propagates: we cannot tell whose it is
        head = f.read(64)
    if not _looks_ours(head):
        raise NotOurs(f"{p} is not a controller state file (no npz of ours)")
    return "ours"


def _read_npy_header(f) -> tuple[tuple[int, ...], np.dtype]:
    version = npy_format.read_magic(f)
    if version == (1, 0):
        shape, fortran, dtype = npy_format.read_array_header_1_0(f)
    elif version == (2, 0):
        shape, fortran, dtype = npy_format.read_array_header_2_0(f)
    else:
        raise Damaged(f"unsupported npy version {version}")
    if fortran:
        raise Damaged("fortran-ordered array")
    return shape, dtype


def state_size(n: int, m: int, kind: str = "homeokinetic") -> int:
    from ._kernel import state_layout
    from ._kernel_imn import state_layout as imn_layout
    layout = imn_layout if kind == "invertmotornstep" else state_layout
    return layout(n, m)["size"][0]


def read(path: str | os.PathLike) -> Saved:
    """Read a state file, checking every size before allocating. Raises NotOurs,
    Damaged, FileNotFoundError or PermissionError."""
    kind = classify(path)
    if kind == "missing":
        raise FileNotFoundError(path)
    if kind == "empty":
        raise Damaged(f"{path} is empty")
    try:
        with zipfile.ZipFile(path) as z:
            names = sorted(z.namelist())
            if names != sorted(ENTRIES):
                raise Damaged(f"entries {names}, expected {list(ENTRIES)}")
            if z.getinfo("meta.npy").file_size > MAX_META_BYTES:
                raise Damaged("metadata too large")
            with z.open("meta.npy") as f:  # small: its size was checked
                text = npy_format.read_array(f, allow_pickle=False)
            if text.shape != () or text.dtype.kind != "U":
                raise Damaged("metadata is not a string")
            meta = json.loads(str(text))
            n, m, kind = _check_meta(meta)
            expected = state_size(n, m, kind)
            info = z.getinfo("state.npy")
            if info.file_size > 8 * expected + 4096:
                raise Damaged(f"state entry of {info.file_size} bytes for {n}x{m}")
            with z.open("state.npy") as f:
                shape, dtype = _read_npy_header(f)
                if shape != (expected,) or dtype != np.float64:
                    raise Damaged(f"state of shape {shape} {dtype}, expected ({expected},) "
                                  f"float64 for {n} sensors x {m} motors")
                state = np.frombuffer(f.read(8 * expected), dtype=np.float64).copy()
    except (zipfile.BadZipFile, EOFError, OSError, ValueError, UnicodeDecodeError,
            json.JSONDecodeError) as exc:
        if isinstance(exc, (Damaged, PermissionError)):
            raise
        raise Damaged(f"cannot read {path}: {type(exc).__name__}: {exc}") from None
    if state.shape != (expected,) or not np.all(np.isfinite(state)):
        raise Damaged("state is truncated or has non-finite values")
    return Saved(n, m, dict(meta["params"]), dict(meta.get("counters") or {}), state, kind)


def _check_meta(meta) -> tuple[int, int, str]:
    if not isinstance(meta, dict):
        raise Damaged("metadata is not a JSON object")
    extra = set(meta) - META_KEYS
    if extra or not {"n", "m", "params"} <= set(meta):
        raise Damaged(f"metadata keys {sorted(meta)}, expected {sorted(META_KEYS)}")
    kinds = {f: k for k, f in FORMATS.items()}
    if meta.get("format", FORMAT) not in kinds:
        raise Damaged(f"format {meta['format']!r}, expected one of {sorted(kinds)}")
    kind = kinds[meta.get("format", FORMAT)]
    n, m = meta["n"], meta["m"]
    for name, v in (("n", n), ("m", m)):
        if not isinstance(v, int) or isinstance(v, bool) or not 1 <= v <= MAX_SIZE:
            raise Damaged(f"metadata {name} = {v!r}, expected an integer in 1..{MAX_SIZE}")
    if not isinstance(meta["params"], dict):
        raise Damaged("metadata params is not an object")
    counters = meta.get("counters")
    if counters is not None and not (isinstance(counters, dict) and all(
            isinstance(v, int) and not isinstance(v, bool) for v in counters.values())):
        raise Damaged("metadata counters are not integers")
    return n, m, kind


def write(path: str | os.PathLike, n: int, m: int, params: dict, counters: dict,
          state: np.ndarray, kind: str = "homeokinetic") -> Path:
    """Atomic save (atomic_file). Returns the file written. Raises OSError (nothing
    replaced) if it cannot be written."""
    meta = json.dumps({"format": FORMATS[kind], "n": n, "m": m, "params": params,
                       "counters": counters})
    with atomic_file(path) as f:
        np.savez(f, state=np.asarray(state, dtype=np.float64), meta=np.array(meta))
    return Path(os.path.realpath(path))


def quarantine(path: str | os.PathLike) -> Path:
    """Move a damaged state file aside as `<path>.corrupt.N` (first free N)."""
    p = Path(path)
    for i in range(1, 10_000):
        dest = p.with_name(f"{p.name}.corrupt.{i}")
        if not dest.exists():
            os.rename(p, dest)  # same folder: atomic, never replaces (checked just before)
            return dest
    raise OSError(f"too many .corrupt copies of {p}")
