"""The initial input ``U_0`` of a config (``controller.initial_input``): one ``.npy`` of N finite reals."""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from .._types import Array
from ..config import ConfigError, ExperimentConfig, initial_input_path


def load_initial_input(config: ExperimentConfig, inputs: int = 1) -> Array | None:
    """``U_0`` from ``controller.initial_input`` (a .npy file of N finite real numbers, or
    (N, m) for a plant of m > 1 inputs), or None.

    Anything else is refused with a ConfigError naming the file: a directory, an empty file,
    an .npz archive, a file that is not .npy, a truncated one, an array of the wrong shape,
    of complex, boolean, text or object values, or with NaN or inf in it.
    """
    name = config.controller.initial_input
    p = initial_input_path(config)
    if name is None or p is None:
        return None
    what = f"initial input {name!r}"
    if p.is_dir():
        raise ConfigError(f"{what} is a directory; --input / controller.initial_input takes a .npy file")
    if not p.is_file():
        raise ConfigError(f"{what} does not exist; check --input / controller.initial_input")
    try:
        with p.open("rb") as fh:
            magic = fh.read(6)
        if not magic:
            raise ConfigError(f"{what} is an empty file; save U_0 with numpy.save")
        if magic.startswith(b"PK"):
            raise ConfigError(f"{what} is an .npz archive; give one array saved with numpy.save (.npy)")
        if magic != b"\x93NUMPY":
            raise ConfigError(f"{what} is not a .npy file (no .npy header); save U_0 with numpy.save")
        u: NDArray[Any] = np.load(p, allow_pickle=False)
    except (ValueError, OSError, EOFError) as exc:
        if isinstance(exc, ConfigError):
            raise
        first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise ConfigError(f"{what} is not a readable .npy array ({first}); save U_0 with numpy.save") from None
    if u.dtype.kind not in "iuf":
        raise ConfigError(f"{what} must hold real numbers (float or integer), got dtype {u.dtype}")
    n = config.trial.samples
    want = (n,) if inputs == 1 else (n, inputs)
    if u.shape != want:
        raise ConfigError(
            f"{what} must have shape {want} (trial.duration / trial.dt samples x inputs), got {u.shape}".replace(
                f"({n},) (trial.duration / trial.dt samples x inputs)", f"({n},) (trial.duration / trial.dt samples)"
            )
        )
    u = u.astype(np.float64)
    bad = int(np.count_nonzero(~np.isfinite(u)))
    if bad:
        raise ConfigError(f"{what} has {bad} non-finite values (NaN or inf); every sample must be finite")
    return u


__all__ = ["load_initial_input"]
