"""Sweep tasks (issue 12): results identical to the code before the task rework, and each
task carrying its model (MJCF text, resolved config) so a worker needs only the package.

The "before" tables (``fixtures/sweep_tiny_before.json``) were written by ``run_sweep`` of
:data:`test_sweep.TINY` with the code of commit e63f62a (tasks = the spec + run ids, each
worker expanding the spec itself), before the tasks carried resolved configs and files, on the
numerics of ``fixtures/numerics.json`` (written again there in session 5: the earlier
machine's copy is ``fixtures/other_numerics/``). On those numerics they are compared exactly;
elsewhere within ``numerics.RTOL``/``ATOL`` (``tests/numerics.py``). A change that moves
results on purpose (a new identification) regenerates the file the same way: run
``run_sweep(from_dict(TINY), out, workers=2, chunk_size=3)`` and dump both tables'
``to_pydict()`` under "runs" and "trials".
"""

from __future__ import annotations

import json
import math
import shutil
from pathlib import Path

import numpy as np
import pytest

import numerics

pa = pytest.importorskip("pyarrow")

from ailc_mj.config import preset_config, resolve_model_path  # noqa: E402
from ailc_mj.sweep.runner import run_sweep, tasks_of  # noqa: E402
from ailc_mj.sweep.spec import from_dict  # noqa: E402
from ailc_mj.sweep.store import SweepStore  # noqa: E402
from ailc_mj.sweep.task import run_task  # noqa: E402
from test_sweep import TINY  # noqa: E402

BEFORE = Path(__file__).parent / "fixtures" / "sweep_tiny_before.json"


def _assert_same_columns(got: dict, want: dict, what: str) -> None:
    """Exactly: the same code on the same numerics (both computed here)."""
    assert list(got) == list(want), what
    for name, x in want.items():
        y = got[name]
        assert len(x) == len(y), f"{what}.{name}"
        for i, (a, b) in enumerate(zip(x, y, strict=True)):
            # exact: the same code on the same machine; NaN (no value) equals NaN
            same = a == b or (isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b))
            assert same, f"{what}.{name}[{i}]: {b!r} != before {a!r}"


@pytest.mark.parametrize(("workers", "chunk_size"), [(2, None), (1, 5)])
def test_sweep_tables_equal_the_tables_from_before_the_task_rework(
    tmp_path: Path, workers: int, chunk_size: int | None
) -> None:
    before = json.loads(BEFORE.read_text())
    assert before["spec"] == json.loads(json.dumps(TINY))  # the fixture is of this spec
    run_sweep(from_dict(TINY), tmp_path / "s", workers=workers, chunk_size=chunk_size, progress=False)
    runs, trials = SweepStore(tmp_path / "s").finalize()
    if numerics.exact_here():
        _assert_same_columns(runs.to_pydict(), before["runs"], "runs")
        _assert_same_columns(trials.to_pydict(), before["trials"], "trials")
        return
    for what, table in (("runs", runs), ("trials", trials)):
        numerics.assert_close_elsewhere(what, numerics.rows(before[what]), table.to_pylist())


def test_a_task_runs_without_the_model_file_it_was_built_from(tmp_path: Path) -> None:
    """The task carries the MJCF text and U_0: deleting both files after the task is built
    changes nothing (a worker on another machine has neither at that path)."""
    model = tmp_path / "models" / "my_slider.xml"
    model.parent.mkdir()
    shutil.copy(resolve_model_path(preset_config("paper-case1")), model)
    u0 = tmp_path / "u0.npy"
    np.save(u0, np.full(400, 0.01))
    spec = from_dict(
        {
            **TINY,
            "set": {**TINY["set"], "plant.model": str(model), "controller.initial_input": str(u0)},
            "axis": TINY["axis"][:1],
            "repetitions": 1,
        }
    )
    task = next(tasks_of(spec, [spec.expand()]))
    assert len(task.files) == 2  # the MJCF and U_0, once each for both runs
    assert all(c.plant.model.startswith("file:") for c in task.configs)
    want = run_task(task)
    model.unlink()
    u0.unlink()
    import pickle

    got = run_task(pickle.loads(pickle.dumps(task)))  # as a worker receives it
    assert got == want or _nan_equal(got, want)
    assert [r["run"] for r in got[0]] == [0, 1]
    assert got[0][0]["status"] in ("converged", "max_iterations", "diverged")


def _nan_equal(a: object, b: object) -> bool:
    if isinstance(a, float) and isinstance(b, float):
        return a == b or (math.isnan(a) and math.isnan(b))
    if isinstance(a, (list, tuple)) and isinstance(b, (list, tuple)):
        return len(a) == len(b) and all(_nan_equal(x, y) for x, y in zip(a, b, strict=True))
    if isinstance(a, dict) and isinstance(b, dict):
        return a.keys() == b.keys() and all(_nan_equal(a[k], b[k]) for k in a)
    return a == b


def test_an_mjcf_that_refers_to_other_files_is_shipped_by_path(tmp_path: Path) -> None:
    """Its meshes/includes would not follow it, so the config keeps the path."""
    text = resolve_model_path(preset_config("paper-case1")).read_text()
    model = tmp_path / "with_asset.xml"
    model.write_text(text.replace("<mujoco", '<!-- <include file="parts.xml"/> -->\n<mujoco', 1))
    spec = from_dict({**TINY, "set": {**TINY["set"], "plant.model": str(model)}, "axis": TINY["axis"][:1]})
    task = next(tasks_of(spec, [spec.expand()[:1]]))
    assert task.files == {}
    assert task.configs[0].plant.model == str(model)


@pytest.mark.slow
def test_a_sweep_with_runs_missing_resumes_through_dask_local(tmp_path: Path) -> None:
    """Half the parts deleted (a sweep stopped halfway), ``--resume`` on a LocalCluster runs the
    rest: the tables equal the uninterrupted local pool's (how monte_carlo_10k.toml continues)."""
    pytest.importorskip("distributed")
    spec = from_dict(TINY)
    run_sweep(spec, tmp_path / "whole", workers=2, chunk_size=2, progress=False)
    shutil.copytree(tmp_path / "whole", tmp_path / "half")
    parts = sorted((tmp_path / "half" / "parts").glob("runs-*.parquet"))
    assert len(parts) == 4
    for p in parts[::2]:
        p.unlink()
        (p.parent / p.name.replace("runs-", "trials-")).unlink()
    store = SweepStore(tmp_path / "half")
    assert len(store.prepare(spec.to_dict(), resume=True)) == 4
    try:
        report = run_sweep(spec, store, workers=2, dask="local", progress=False)
    finally:
        store.close()
    assert (report.runs, report.skipped) == (4, 4)
    a, b = SweepStore(tmp_path / "half").finalize(), SweepStore(tmp_path / "whole").finalize()
    for x, y in zip(a, b, strict=True):
        _assert_same_columns(x.to_pydict(), y.to_pydict(), "table")
