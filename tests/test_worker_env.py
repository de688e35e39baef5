"""The environment of ailc-mj and of the processes a sweep starts: single-threaded BLAS and MuJoCo
without an OpenGL backend (ailc_mj.sweep.executors.WORKER_ENV), each kept where the user set it."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from ailc_mj.sweep.executors import WORKER_ENV, local_pool, worker_env

ROOT = Path(__file__).resolve().parents[1]


def _probe() -> tuple[str | None, str | None, bool]:
    import mujoco

    return os.environ.get("MUJOCO_GL"), os.environ.get("OPENBLAS_NUM_THREADS"), hasattr(mujoco, "GLContext")


def test_pool_workers_import_mujoco_without_opengl(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.delenv("MUJOCO_GL", raising=False)
    with local_pool(1) as pool:
        gl, blas, has_gl = pool.submit(_probe).result(timeout=120)
    assert (gl, blas, has_gl) == ("disable", "1", False)
    assert "MUJOCO_GL" not in os.environ  # restored in this process


def test_worker_env_keeps_what_the_user_set(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("MUJOCO_GL", "egl")
    monkeypatch.delenv("OMP_NUM_THREADS", raising=False)
    with worker_env():
        assert os.environ["MUJOCO_GL"] == "egl"
        assert os.environ["OMP_NUM_THREADS"] == WORKER_ENV["OMP_NUM_THREADS"]
    assert os.environ["MUJOCO_GL"] == "egl" and "OMP_NUM_THREADS" not in os.environ


def test_the_command_line_imports_mujoco_without_opengl() -> None:
    code = (
        "import json, sys\n"
        "from ailc_mj.cli.main import main\n"
        "main(['presets'])\n"
        "import mujoco\n"
        "print(json.dumps(hasattr(mujoco, 'GLContext')))\n"
    )
    env = {k: v for k, v in os.environ.items() if k != "MUJOCO_GL"} | {"PYTHONPATH": str(ROOT / "src")}
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, check=True).stdout
    assert json.loads(out.splitlines()[-1]) is False
