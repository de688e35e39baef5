"""Packages that load their names on first use (ailc_mj._lazy): every public name resolves to
its submodule's object, dir() lists them before they load, an unknown name is an AttributeError,
and importing a light name leaves the heavy submodules unloaded."""

from __future__ import annotations

import importlib
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ["ailc_mj.io", "ailc_mj.loop", "ailc_mj.identification", "ailc_mj.recording"]


@pytest.mark.parametrize("name", PACKAGES)
def test_every_public_name_is_its_submodules(name: str) -> None:
    pkg = importlib.import_module(name)
    assert set(pkg.__all__) <= set(dir(pkg))
    for attr in pkg.__all__:
        value = getattr(pkg, attr)
        where = importlib.import_module(f"{name}.{pkg._WHERE[attr]}")
        assert value is getattr(where, attr)
    with pytest.raises(AttributeError, match="no attribute 'nope'"):
        _ = pkg.nope


def test_a_light_name_leaves_the_heavy_parts_unloaded() -> None:
    code = (
        "import json, sys\n"
        "from ailc_mj.loop import IdOutcome, Status\n"
        "from ailc_mj.recording import record_sweep\n"
        "print(json.dumps([m in sys.modules for m in "
        "('ailc_mj.loop.drivers', 'ailc_mj.control', 'ailc_mj.identification.output_error', "
        "'ailc_mj.recording.run', 'scipy.linalg')]))\n"
    )
    env = {**os.environ, "PYTHONPATH": str(ROOT / "src")}
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, check=True).stdout
    assert json.loads(out) == [False] * 5
