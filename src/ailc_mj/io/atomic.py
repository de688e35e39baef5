"""ONE atomic write, used for every file ailc_mj writes: a temporary file beside the target,
fsync, rename. A process killed at any moment leaves the old file or the new one, never half of
one; the temporary file is removed on any exception (KeyboardInterrupt included). The new file
gets the mode any other program's would: ``0o666 & ~umask`` (``mkstemp`` alone creates 0600).

JSON (NaN and inf as null) and npz (no pickles) are written through it here.
"""

from __future__ import annotations

import contextlib
import json
import math
import os
import re
import tempfile
import zipfile
from collections.abc import Callable, Iterator, Mapping
from pathlib import Path
from typing import IO, Any

import numpy as np

_TEMP = re.compile(r"^\..+\.tmp(\.png)?$")


def umask() -> int:
    """The process's umask (read from /proc where possible: no set-and-restore race)."""
    try:
        with open("/proc/self/status") as fh:
            for line in fh:
                if line.startswith("Umask:"):
                    return int(line.split()[1], 8)
    except (OSError, ValueError, IndexError):
        pass
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike[str], *, fsync: bool = True) -> Iterator[Path]:
    """A temporary path beside ``path``; on success it becomes ``path`` atomically.

    The caller writes the temporary file (by name: for writers that want a path, such as
    pyarrow or rerun). On leaving the block it is given the mode ``0o666 & ~umask``,
    fsynced and renamed over ``path``; on any exception it is removed.
    """
    path = Path(path)
    fd, name = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    os.close(fd)
    tmp = Path(name)
    try:
        yield tmp
        os.chmod(tmp, 0o666 & ~umask())
        if fsync:
            fd = os.open(tmp, os.O_RDONLY)
            try:
                os.fsync(fd)
            finally:
                os.close(fd)
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def atomic_write(path: str | os.PathLike[str], write: Callable[[IO[bytes]], Any]) -> None:
    """Write ``path`` atomically through ``write(binary_file)`` (see :func:`atomic_path`)."""
    with atomic_path(path) as tmp, open(tmp, "wb") as fh:
        write(fh)


def atomic_write_text(path: str | os.PathLike[str], text: str) -> None:
    """Write ``text`` (UTF-8) to ``path`` atomically."""
    atomic_write(path, lambda fh: fh.write(text.encode()))


def is_temp(name: str) -> bool:
    """True for the name of one of our temporary files (``.NAME.XXXX.tmp``)."""
    return bool(_TEMP.match(name))


def write_json(path: Path, data: Any) -> None:
    """Write ``data`` as JSON atomically (NaN and inf become null)."""
    text = json.dumps(clean(data), indent=2)
    atomic_write(path, lambda fh: fh.write(text.encode()))


def write_npz(path: Path, **arrays: Any) -> None:
    """Write arrays to an npz file atomically."""
    atomic_write(path, lambda fh: np.savez(fh, **arrays))


def write_npz_lazy(path: Path, arrays: Mapping[str, Callable[[], Any]]) -> None:
    """Write an npz file atomically, each array made by its callable only when it is written,
    so that one of them is in memory at a time (the run's stacked trials at N = 1e6); the
    entries are those :func:`write_npz` (``np.savez``) writes: ``NAME.npy``, stored, zip64."""

    def write(fh: IO[bytes]) -> None:
        with zipfile.ZipFile(fh, mode="w", compression=zipfile.ZIP_STORED, allowZip64=True) as zf:
            for key, make in arrays.items():
                with zf.open(key + ".npy", "w", force_zip64=True) as f:
                    np.lib.format.write_array(f, np.asanyarray(make()), allow_pickle=False)

    atomic_write(path, write)


def clean(obj: Any) -> Any:
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else None
    if isinstance(obj, dict):
        return {k: clean(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [clean(v) for v in obj]
    if isinstance(obj, np.generic):
        return clean(obj.item())
    return obj


def plain(obj: Any) -> Any:
    """``obj`` as it reads back from JSON (tuples become lists, non-finite floats None)."""
    return json.loads(json.dumps(clean(obj)))


__all__ = [
    "atomic_path",
    "atomic_write",
    "atomic_write_text",
    "clean",
    "is_temp",
    "plain",
    "umask",
    "write_json",
    "write_npz",
    "write_npz_lazy",
]
