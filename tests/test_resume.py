"""A run SIGKILLed after trial 3 of 8 resumes to the results of an uninterrupted run."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from ailc_mj.cli import main

ROOT = Path(__file__).resolve().parents[1]

CONFIG = """\
preset = "paper-case1"
[plant]
noise_std = 1e-4
x0_std = [1e-3, 1e-3]
[controller]
lam = 0.5
identify_from = "all"
[trial]
duration = 2.0
iterations = 7
seed = 42
"""


def _kill_after_trial_3(toml: Path, out: Path) -> None:
    env = {**os.environ, "PYTHONPATH": str(ROOT / "src"), "AILC_MJ_TEST_PAUSE_AFTER": "3"}
    proc = subprocess.Popen(
        [sys.executable, "-m", "ailc_mj.cli", "run", "--config", str(toml), "--out", str(out)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=env,
    )
    try:
        assert proc.stdout is not None
        for line in proc.stdout:
            if line.startswith("paused after trial 3"):
                break
        else:
            pytest.fail(f"the run ended before trial 3: {proc.stderr.read() if proc.stderr else ''}")
        proc.send_signal(signal.SIGKILL)
        proc.wait(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == -signal.SIGKILL


def test_sigkilled_run_resumes_to_the_uninterrupted_result(tmp_path: Path) -> None:
    toml = tmp_path / "exp.toml"
    toml.write_text(CONFIG)
    killed, whole = tmp_path / "killed", tmp_path / "whole"

    _kill_after_trial_3(toml, killed)
    summary = json.loads((killed / "summary.json").read_text())
    assert summary["status"] == "running"
    assert [r["k"] for r in summary["iterations"]] == [0, 1, 2, 3]
    assert sorted(p.name for p in (killed / "trials").glob("k*.npz")) == [f"k{k:03d}.npz" for k in range(4)]
    assert not (killed / "trials.npz").exists()

    assert main(["run", "--resume", str(killed), "--quiet"]) == 0
    assert main(["run", "--config", str(toml), "--out", str(whole), "--quiet"]) == 0

    a, b = (json.loads((d / "summary.json").read_text()) for d in (killed, whole))
    assert a["status"] == b["status"] and a["best_k"] == b["best_k"]
    assert len(a["iterations"]) == len(b["iterations"]) == 8
    timing = {"trial_seconds", "controller_seconds"}
    for ra, rb in zip(a["iterations"], b["iterations"], strict=True):
        assert {k: v for k, v in ra.items() if k not in timing} == {k: v for k, v in rb.items() if k not in timing}
    with np.load(killed / "trials.npz") as za, np.load(whole / "trials.npz") as zb:
        assert sorted(za.files) == sorted(zb.files)
        for name in za.files:
            # same seed, same per-trial generators, same stored state: bit for bit
            np.testing.assert_array_equal(za[name], zb[name], err_msg=name)
    for k in range(8):
        with np.load(killed / "trials" / f"k{k:03d}.npz") as za, np.load(whole / "trials" / f"k{k:03d}.npz") as zb:
            for name in zb.files:
                np.testing.assert_array_equal(za[name], zb[name], err_msg=f"k{k} {name}")


def test_resume_of_a_finished_run_is_refused(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    toml = tmp_path / "exp.toml"
    toml.write_text(CONFIG.replace("iterations = 7", "iterations = 1"))
    out = tmp_path / "done"
    assert main(["run", "--config", str(toml), "--out", str(out), "--quiet"]) == 0
    capsys.readouterr()
    assert main(["run", "--resume", str(out)]) == 2
    assert "already finished (max_iterations); nothing to resume" in capsys.readouterr().err
