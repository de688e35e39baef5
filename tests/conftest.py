"""Shared fixtures. Tests run headless (matplotlib Agg) and never touch the network."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

os.environ.setdefault("MPLBACKEND", "Agg")

ROOT = Path(__file__).resolve().parents[1]
MODEL = ROOT / "models" / "slider_spring_damper.xml"


@pytest.fixture
def model_path() -> Path:
    return MODEL
