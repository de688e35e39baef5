"""An MJCF file parsed once per process (plant/mujoco.py load_mjcf): each plant gets its own copy,
equal to a fresh parse; an edited file is parsed again; a file naming other files is never kept."""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np

from ailc_mj.plant import mujoco as plant_mujoco
from ailc_mj.plant.mujoco import MujocoPlant, load_mjcf

SLIDER = Path(plant_mujoco.__file__).resolve().parents[1] / "_models" / "slider_spring_damper.xml"


def _arrays(model: mujoco.MjModel) -> dict[str, np.ndarray]:
    out = {}
    for name in dir(model):
        if name.startswith("_"):
            continue
        try:
            v = getattr(model, name)
        except Exception:
            continue
        if isinstance(v, np.ndarray):
            out[name] = v.copy()
    return out


def test_a_copy_equals_a_fresh_parse_and_is_its_own(tmp_path: Path) -> None:
    f = tmp_path / "slider.xml"
    f.write_bytes(SLIDER.read_bytes())
    first, second = load_mjcf(f), load_mjcf(f)
    fresh = mujoco.MjModel.from_xml_path(str(f))
    assert first is not second
    a, b = _arrays(second), _arrays(fresh)
    assert a.keys() == b.keys() and len(a) > 50
    for k in a:
        assert np.array_equal(a[k], b[k], equal_nan=True), k
    first.jnt_stiffness[0] = 123.0  # one plant's change reaches no other
    assert load_mjcf(f).jnt_stiffness[0] == fresh.jnt_stiffness[0]


def test_an_edited_file_is_parsed_again(tmp_path: Path) -> None:
    f = tmp_path / "slider.xml"
    text = SLIDER.read_text()
    f.write_text(text)
    assert load_mjcf(f).jnt_stiffness[0] == 0.04
    f.write_text(text.replace('stiffness="0.04"', 'stiffness="0.09"'))
    assert load_mjcf(f).jnt_stiffness[0] == 0.09


def test_a_file_naming_other_files_is_not_kept(tmp_path: Path) -> None:
    part = tmp_path / "part.xml"
    part.write_text(
        '<mujoco><worldbody><body name="b"><joint type="slide"/><geom size="0.1" mass="1"/></body></worldbody></mujoco>'
    )
    main = tmp_path / "main.xml"
    main.write_text('<mujoco><include file="part.xml"/></mujoco>')
    before = len(plant_mujoco._PARSED)
    assert load_mjcf(main).nbody == 2
    assert len(plant_mujoco._PARSED) == before


def test_plants_from_one_file_run_alike(tmp_path: Path) -> None:
    u = np.sin(np.linspace(0.0, 3.0, 200))

    def run(zeta: float, omega_n: float) -> np.ndarray:
        plant = MujocoPlant(SLIDER, dt=0.01, zeta=zeta, omega_n=omega_n, mass=1.0)
        return plant.run_trial(u, x0=np.zeros(2), rng=np.random.default_rng(0)).y

    ys = [run(0.3, 0.5), run(0.3, 0.5)]
    other = run(0.1, 0.2)
    assert np.array_equal(ys[0], ys[1]) and not np.array_equal(ys[0], other)
