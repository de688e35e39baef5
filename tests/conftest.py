"""Shared fixtures. Tests run headless (matplotlib Agg) and never touch the network."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

os.environ.setdefault("MPLBACKEND", "Agg")
# Before numpy loads: multi-threaded OpenBLAS on the tiny matrices of the identification
# made runs several times slower on 2 cores (see ailc_mj.sweep).
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

ROOT = Path(__file__).resolve().parents[1]
MODEL = ROOT / "models" / "slider_spring_damper.xml"


@pytest.fixture
def model_path() -> Path:
    return MODEL
