"""Where a result file came from: the command, the package version and its git commit, and the
versions of the numerical libraries (a result's last bits depend on them and on the CPU).

Written into ``report.md`` (``ailc-mj reproduce``) and a sweep's ``summary.md`` so that a
committed result names what made it. The commit is read with ``git`` from the package's own
folder (an editable install in a clone); it is left out when that is not a git checkout or
git is missing. ``with modified source`` is added when the package's source differs from the commit,
so a result made from uncommitted code says so.
"""

from __future__ import annotations

import importlib.metadata
import shlex
import subprocess
from collections.abc import Sequence
from pathlib import Path

_PACKAGE_DIR = Path(__file__).resolve().parent


def package_version() -> str:
    """The installed ``ailc_mj`` version, or ``"unknown"``."""
    try:
        return importlib.metadata.version("ailc_mj")
    except importlib.metadata.PackageNotFoundError:  # pragma: no cover - depends on the install
        return "unknown"


def _git(*args: str) -> subprocess.CompletedProcess[str] | None:
    try:
        return subprocess.run(
            ["git", "-C", str(_PACKAGE_DIR), *args], capture_output=True, text=True, timeout=5, check=False
        )
    except (OSError, subprocess.SubprocessError):  # pragma: no cover - depends on the machine
        return None


def git_commit() -> str | None:
    """Short commit of the package's checkout (``"... with modified source"`` if it differs); None off git."""
    head = _git("rev-parse", "--short=12", "HEAD")
    if head is None or head.returncode != 0 or not head.stdout.strip():
        return None
    dirty = _git("diff", "--quiet", "HEAD", "--", ".")
    modified = dirty is not None and dirty.returncode == 1
    return head.stdout.strip() + (" with modified source" if modified else "")


# The libraries whose arithmetic a result's last bits depend on (the CPU is the other part:
# tests/numerics.py). Read from the installed metadata: nothing is imported.
NUMERICS = ("numpy", "scipy", "mujoco")


def numerics_versions() -> str:
    """``numpy X, scipy Y, mujoco Z`` as installed (``?`` for one that is not)."""
    out = []
    for name in NUMERICS:
        try:
            out.append(f"{name} {importlib.metadata.version(name)}")
        except importlib.metadata.PackageNotFoundError:  # pragma: no cover - a dependency
            out.append(f"{name} ?")
    return ", ".join(out)


def describe(command: Sequence[str] | str | None) -> str:
    """``made by `CMD` with ailc_mj VERSION (numpy X, scipy Y, mujoco Z) at commit C``; without a
    command, says it was the Python API."""
    if command is None:
        what = "made through the Python API (no command line recorded)"
    else:
        cmd = command if isinstance(command, str) else shlex.join(list(command))
        what = f"made by `{cmd}`"
    commit = git_commit()
    versions = f"with ailc_mj {package_version()} ({numerics_versions()})"
    return f"{what} {versions}" + (f" at commit {commit}" if commit else "")


__all__ = ["describe", "git_commit", "numerics_versions", "package_version"]
