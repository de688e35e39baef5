"""Where the files a config names are found: as given, next to its TOML, or packaged with ailc_mj."""

from __future__ import annotations

import re
from functools import lru_cache
from importlib import resources
from pathlib import Path

from .schema import ExperimentConfig


@lru_cache(maxsize=64)
def packaged_model(name: str) -> Path | None:
    """The MJCF ``name`` packaged with ailc_mj (``ailc_mj/_models/``), or None if there is none.

    Cached: the package's files do not change while it runs, and a sweep's main process asks
    once per run (0.2 ms each through importlib.resources)."""
    path = Path(str(resources.files("ailc_mj").joinpath("_models", name)))
    return path if path.is_file() else None


def resolve_model_path(config: ExperimentConfig) -> Path:
    """Where the plant's MJCF file is: as given (absolute, or in the working directory), next to
    the TOML file, or packaged with ailc_mj by its file name (the bundled slider); else the
    working-directory path, which a caller reports as missing."""
    p = Path(config.plant.model)
    if p.is_absolute():
        return p
    candidates = [Path.cwd() / p]
    if config.base_dir:
        candidates.append(Path(config.base_dir) / p)
    for c in candidates:
        if c.is_file():
            return c
    return packaged_model(p.name) or candidates[0]


_NAMES_FILES = re.compile(rb"""\bfile\s*=""")


def mjcf_names_other_files(text: bytes) -> bool:
    """Whether an MJCF's text names other files (``file=``: includes, meshes, textures), which
    its text alone does not carry and which may change without it."""
    return _NAMES_FILES.search(text) is not None


def initial_input_path(config: ExperimentConfig) -> Path | None:
    """Where ``controller.initial_input`` is read from: as given, else beside the config file."""
    name = config.controller.initial_input
    if name is None:
        return None
    p = Path(name)
    if not p.is_absolute() and not p.exists() and config.base_dir:
        p = Path(config.base_dir) / p
    return p


__all__ = ["initial_input_path", "mjcf_names_other_files", "packaged_model", "resolve_model_path"]
