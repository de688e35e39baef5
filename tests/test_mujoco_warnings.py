"""MuJoCo's own warnings become the plant's error message (the run's status message); nothing
reaches stderr and no ``MUJOCO_LOG.TXT`` is written (issue 9)."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import threading
from pathlib import Path
from typing import Any

import mujoco
import numpy as np
import pytest

from ailc_mj.plant import PlantError, TrialRequest
from ailc_mj.plant.mujoco import MujocoPlant
from ailc_mj.plant.mujoco_batch import MujocoPlantBatch
from ailc_mj.plant.warnings import captured_warnings

ROOT = Path(__file__).resolve().parents[1]
HUGE = np.full(100, 1e300)  # finite, so the plant accepts it; MuJoCo calls it a bad control


def _rng() -> np.random.Generator:
    return np.random.default_rng(0)


def test_a_diverging_trial_says_what_mujoco_said(
    model_path: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capfd: Any
) -> None:
    monkeypatch.chdir(tmp_path)
    found = mujoco.get_mju_user_warning()  # MuJoCo's default (None), or the test session's sentinel
    plant = MujocoPlant(model_path, dt=0.01)
    capfd.readouterr()
    with pytest.raises(PlantError) as info:
        plant.run_trial(HUGE, x0=np.zeros(2), rng=_rng())
    msg = str(info.value)
    assert "diverged (mjWARN_BADCTRL" in msg
    assert "MuJoCo says: Nan, Inf or huge value in CTRL at ACTUATOR 0" in msg
    assert "\n" not in msg
    out, err = capfd.readouterr()
    assert (out, err) == ("", "")
    assert not (tmp_path / "MUJOCO_LOG.TXT").exists()
    assert mujoco.get_mju_user_warning() is found  # the handler found is back


def test_the_callers_own_handler_is_kept(model_path: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(tmp_path)
    theirs: list[str] = []
    mujoco.set_mju_user_warning(theirs.append)
    try:
        with pytest.raises(PlantError, match="Nan, Inf or huge value"):
            MujocoPlant(model_path, dt=0.01).run_trial(HUGE, x0=np.zeros(2), rng=_rng())
        assert theirs == []  # the plant's capture took it while the rollout ran
        model = mujoco.MjModel.from_xml_path(str(model_path))
        data = mujoco.MjData(model)
        data.qpos[0] = np.nan
        mujoco.mj_checkPos(model, data)  # a warning outside any capture: theirs again
        assert len(theirs) == 1 and "QPOS" in theirs[0]
    finally:
        mujoco.set_mju_user_warning(None)


def test_nested_and_concurrent_captures_each_see_the_warnings(model_path: Path) -> None:
    plants = [MujocoPlant(model_path, dt=0.01) for _ in range(4)]
    errors: list[str] = []

    def fail(p: MujocoPlant) -> None:
        try:
            p.run_trial(HUGE, x0=np.zeros(2), rng=_rng())
        except PlantError as exc:
            errors.append(str(exc))

    with captured_warnings() as outer:
        threads = [threading.Thread(target=fail, args=(p,)) for p in plants]
        for t in threads:
            t.start()
        for t in threads:
            t.join()
    assert len(errors) == 4 and all("Nan, Inf or huge value in CTRL" in e for e in errors)
    assert len(outer) >= 4 and all("CTRL" in t for t in outer)
    assert mujoco.get_mju_user_warning() is None


@pytest.mark.parametrize("nthread", [1, 2])
def test_a_batch_reports_the_diverging_plant_and_keeps_the_others(model_path: Path, nthread: int) -> None:
    """A batched rollout leaves the datas' warning counters at 0; the captured message is what
    tells it to rerun plant by plant (before, a bad control came back as zeros)."""
    plants = [MujocoPlant(model_path, dt=0.01) for _ in range(3)]
    u_ok = np.sin(np.linspace(0.0, 3.0, 100))
    batch = MujocoPlantBatch(plants, nthread=nthread)
    inputs = [u_ok, HUGE, 2.0 * u_ok]
    got = batch.run_trials([TrialRequest(i, u, np.zeros(2), _rng()) for i, u in enumerate(inputs)])
    assert isinstance(got[1], PlantError) and "Nan, Inf or huge value in CTRL" in str(got[1])
    for j, u in ((0, u_ok), (2, 2.0 * u_ok)):
        alone = MujocoPlant(model_path, dt=0.01).run_trial(u, x0=np.zeros(2), rng=_rng())
        np.testing.assert_array_equal(got[j].y, alone.y)  # type: ignore[union-attr]


@pytest.mark.slow
def test_a_run_whose_plant_fails_prints_nothing_of_mujoco(tmp_path: Path) -> None:
    """Through the command line: the status message carries MuJoCo's text, stderr does not,
    and the working directory gets no MUJOCO_LOG.TXT."""
    # Trial 0 (U = 0) runs; the P-type gain 1e300 makes U_1 about 1e299 N: a bad control.
    body = '[controller]\nlaw = "arimoto"\ngain = 1e300\n[trial]\nduration = 2.0\niterations = 2\n'
    (tmp_path / "exp.toml").write_text('preset = "paper-case1"\n' + body)
    env = {**os.environ, "PYTHONPATH": str(ROOT / "src")}
    argv = ["run", "--config", "exp.toml", "--out", "out", "--no-record", "--quiet"]
    proc = subprocess.run(
        [sys.executable, "-m", "ailc_mj", *argv], capture_output=True, text=True, env=env, cwd=tmp_path, timeout=120
    )
    assert "WARNING" not in proc.stderr and "Traceback" not in proc.stderr, proc.stderr
    assert not list(tmp_path.rglob("MUJOCO_LOG.TXT"))
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert summary["status"] == "plant_failed"
    assert summary["message"].startswith("trial 1: the MuJoCo simulation diverged (mjWARN_BADCTRL: MuJoCo says: Nan")


# --- the compiler's warnings on an MJCF that still compiles ---------------------------------------
SERVO = ROOT / "src" / "ailc_mj" / "_models" / "two_mass_servo.xml"


def _warning_servo(d: Path) -> Path:
    """The bundled servo with an armature on its shaft tendon, which MuJoCo (4.2) compiles with a
    warning ("armature on a tendon spanning multiple kinematic branches ..."); skips where this
    MuJoCo does not warn about it."""
    text = SERVO.read_text().replace(
        '<fixed name="shaft" stiffness="3"', '<fixed name="shaft" armature="0.001" stiffness="3"'
    )
    assert 'armature="0.001"' in text
    path = d / "servo_armature.xml"
    path.write_text(text)
    with captured_warnings() as texts:
        mujoco.MjModel.from_xml_path(str(path))
    if not texts:
        pytest.skip(f"MuJoCo {mujoco.__version__} compiles a tendon armature without a warning")
    return path


def test_a_compile_warning_is_one_python_warning_and_writes_no_log(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capfd: Any
) -> None:
    from ailc_mj.plant import MujocoCompileWarning, plant_and_family

    path = _warning_servo(tmp_path)
    monkeypatch.chdir(tmp_path)
    capfd.readouterr()
    unknowns = [{"element": "tendon:shaft", "attribute": "stiffness", "bounds": [0.1, 30.0], "initial": 1.0}]
    with pytest.warns(MujocoCompileWarning) as got:
        loaded = plant_and_family(path, dt=0.01, actuators=["torque"], sensors=["load_angle"], unknowns=unknowns)
    texts = [str(w.message) for w in got if w.category is MujocoCompileWarning]
    assert texts and all("\n" not in t and t.startswith(f"MuJoCo compiling {str(path)!r}: ") for t in texts)
    assert "armature" in texts[0] and "line" in texts[0]
    assert loaded.plant.compile_warnings == tuple(dict.fromkeys(texts))  # type: ignore[attr-defined]
    assert capfd.readouterr() == ("", "")  # MuJoCo printed nothing itself
    assert not (tmp_path / "MUJOCO_LOG.TXT").exists()


def _cli(tmp_path: Path, *argv: str) -> subprocess.CompletedProcess[str]:
    env = {**os.environ, "PYTHONPATH": str(ROOT / "src")}
    return subprocess.run(
        [sys.executable, "-m", "ailc_mj", *argv], capture_output=True, text=True, env=env, cwd=tmp_path, timeout=300
    )


@pytest.mark.slow
def test_the_command_line_says_a_compile_warning_in_one_line_once(tmp_path: Path) -> None:
    """``ailc-mj run`` and a 2-worker ``ailc-mj sweep`` of that MJCF: one ``ailc-mj: warning:``
    line each (not one per worker), exit 0, no MUJOCO_LOG.TXT."""
    path = _warning_servo(tmp_path)
    (tmp_path / "exp.toml").write_text(
        f'preset = "two-mass-servo"\n[plant]\nmodel = "{path.name}"\n[trial]\niterations = 1\n'
    )
    proc = _cli(tmp_path, "run", "--config", "exp.toml", "--out", "out", "--no-record", "--quiet")
    assert proc.returncode == 0, proc.stderr
    lines = proc.stderr.splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"ailc-mj: warning: MuJoCo compiling {str(path)!r}: "), proc.stderr
    spec = 'name = "w"\nbase = "two-mass-servo"\nrepetitions = 4\n[set]\n'
    spec += f'"plant.model" = "{path.name}"\n"trial.iterations" = 1\n'
    (tmp_path / "w.toml").write_text(spec)
    proc = _cli(tmp_path, "sweep", "w.toml", "--out", "sw", "--workers", "2", "--chunk-size", "1", "--no-figures")
    assert proc.returncode == 0, proc.stderr
    warned = [line for line in proc.stderr.splitlines() if "warning" in line.lower()]
    assert len(warned) == 1 and warned[0].startswith("ailc-mj: warning: MuJoCo compiling "), proc.stderr
    assert not list(tmp_path.rglob("MUJOCO_LOG.TXT"))
