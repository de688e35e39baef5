"""Sweeps: spec expansion, lock-step batching, executors, resume, summary, figures.

Tiny sweeps (N = 400, 2 learning updates) keep this file fast; every sweep result is
checked against an independent path (``run_ailc`` run by run, another executor, an
uninterrupted sweep), never against itself.
"""

from __future__ import annotations

import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import mujoco
import numpy as np
import pytest
import scipy

pa = pytest.importorskip("pyarrow")

from ailc_mj.cli import main  # noqa: E402
from ailc_mj.config import with_overrides  # noqa: E402
from ailc_mj.experiment import build  # noqa: E402
from ailc_mj.io import OutputDirError  # noqa: E402
from ailc_mj.loop import run_lockstep  # noqa: E402
from ailc_mj.plant import SequentialTrials  # noqa: E402
from ailc_mj.plant.mujoco_batch import MujocoPlantBatch  # noqa: E402
from ailc_mj.sweep.finish import finish_sweep  # noqa: E402
from ailc_mj.sweep.runner import run_chunk, run_sweep  # noqa: E402
from ailc_mj.sweep.spec import from_dict, load_spec  # noqa: E402
from ailc_mj.sweep.store import SweepDirError, SweepStore, read_tables  # noqa: E402
from ailc_mj.sweep.summary import aggregate  # noqa: E402

SRC = Path(__file__).resolve().parents[1] / "src"

TINY = {
    "name": "tiny",
    "base": "paper-case1",
    "repetitions": 2,
    "seed": 7,
    "set": {"trial.duration": 4.0, "trial.iterations": 2, "plant.noise_std": 1e-4},
    "axis": [
        {"key": "controller.zeta0", "values": [0.1, 5.0]},
        {"key": "controller.mode", "values": ["ailc", "ilc"]},
        {"key": "plant.omega_n", "uniform": [0.15, 0.3]},
    ],
}


def _tiny(**changes: object) -> dict:
    return {**TINY, **changes}


def _same_tables(a: pa.Table, b: pa.Table) -> None:
    assert a.column_names == b.column_names
    assert a.num_rows == b.num_rows
    for name in a.column_names:
        x, y = a.column(name).to_pylist(), b.column(name).to_pylist()
        if isinstance(x[0], float):
            np.testing.assert_array_equal(np.array(x, dtype=float), np.array(y, dtype=float), err_msg=name)
        else:
            assert x == y, name


# --- the spec -----------------------------------------------------------------------------


def test_expand_orders_runs_seeds_and_draws() -> None:
    spec = from_dict(_tiny())
    runs = spec.expand()
    assert (spec.points, spec.runs, len(runs)) == (4, 8, 8)
    assert [r.run for r in runs] == list(range(8))
    # row-major over the axes as listed: the last grid axis varies fastest
    assert [dict(r.values)["controller.mode"] for r in runs[::2]] == ["ailc", "ilc", "ailc", "ilc"]
    assert [dict(r.values)["controller.zeta0"] for r in runs[::2]] == [0.1, 0.1, 5.0, 5.0]
    # noise seeds: base seed + rep (common random numbers over points)
    assert [dict(r.values)["trial.seed"] for r in runs] == [0, 1] * 4
    # random draws: from default_rng([seed, point, rep]), inside the bounds
    expected = np.random.default_rng([7, 3, 1]).uniform(0.15, 0.3)
    assert dict(runs[7].values)["plant.omega_n"] == expected
    assert all(0.15 <= dict(r.values)["plant.omega_n"] <= 0.3 for r in runs)
    assert spec.config(runs[7]).plant.omega_n == expected


def test_logspace_and_linspace_axes() -> None:
    spec = from_dict(
        {
            "base": "paper-case1",
            "axis": [
                {"key": "controller.zeta0", "logspace": [0.01, 10.0, 4]},
                {"key": "controller.lam", "linspace": [0.0, 0.9, 3]},
            ],
        }
    )
    np.testing.assert_allclose(spec.grid_axes[0].grid(), [0.01, 0.1, 1.0, 10.0], rtol=1e-12)
    np.testing.assert_allclose(spec.grid_axes[1].grid(), [0.0, 0.45, 0.9], rtol=1e-12)
    assert spec.runs == 12


@pytest.mark.parametrize(
    ("data", "match"),
    [
        ({"axis": []}, "needs base"),
        ({"base": "paper-case1", "repetitions": 0}, "repetitions must be an integer >= 1, got 0"),
        ({"base": "paper-case1", "axis": [{"key": "controller.lam", "values": [0.5, 1.5]}]}, "controller.lam"),
        ({"base": "paper-case1", "axis": [{"key": "plant.zeta", "uniform": [0.5, 0.1]}]}, "lo < hi"),
        ({"base": "paper-case1", "axis": [{"key": "plant.zeta", "logspace": [0.0, 1.0, 3]}]}, "positive endpoints"),
        ({"base": "paper-case1", "axis": [{"key": "plant.zeta", "range": [0, 1]}]}, "exactly one of"),
        ({"base": "paper-case1", "axis": [{"key": "plant.zetta", "values": [0.1]}]}, "unknown key plant.zetta"),
        ({"base": "no-such-preset"}, "unknown preset"),
        ({"base": "paper-case1", "bogus": 1}, "unknown sweep key 'bogus'"),
    ],
)
def test_bad_specs_name_the_problem(data: dict, match: str) -> None:
    with pytest.raises(ValueError, match=match):  # SweepSpecError or ConfigError, both ValueErrors
        from_dict(data)


def test_load_spec_with_toml_base(tmp_path: Path) -> None:
    (tmp_path / "base.toml").write_text('preset = "paper-case2"\n[trial]\niterations = 3\n')
    (tmp_path / "s.toml").write_text('base = "base.toml"\n[[axis]]\nkey = "controller.lam"\nvalues = [0.5, 0.9]\n')
    spec = load_spec(tmp_path / "s.toml")
    assert spec.name == "s" and spec.base_config.trial.iterations == 3
    assert spec.base_config.controller.zeta0 == 0.08


# --- lock step and batched rollouts --------------------------------------------------------


def test_batched_lockstep_equals_run_ailc_run_by_run() -> None:
    base = with_overrides(from_dict(_tiny()).base_config, {"trial.iterations": 4})
    cfgs = [
        with_overrides(base, {"plant.zeta": z, "controller.mode": m, "trial.seed": s})
        for z, m, s in [(0.1, "ailc", 0), (0.3, "ailc", 1), (0.1, "ilc", 2), (0.05, "ilc", 3)]
    ]
    # runs that stop early must drop out without disturbing the others: deadbeat ILC from
    # [5, 5] diverges at trial 2, deadbeat AILC without noise converges at trial 2
    deadbeat = {"controller.lam": 0.0, "plant.noise_std": 0.0}
    cfgs.append(with_overrides(base, {**deadbeat, "controller.mode": "ilc"}))
    cfgs.append(with_overrides(base, deadbeat))
    alone = [build(c).run() for c in cfgs]
    exps = [build(c) for c in cfgs]
    together = run_lockstep([e.stepper() for e in exps], MujocoPlantBatch([e.plant for e in exps]))
    assert [s.status.value for s in alone[-2:]] == ["diverged", "converged"]
    assert {len(s.records) for s in alone} == {3, 5}
    for a, b in zip(alone, together, strict=True):
        assert (a.status, a.message, a.best_k) == (b.status, b.message, b.best_k)
        for name in ("u", "y", "e", "position", "velocity"):
            np.testing.assert_array_equal(a.stack(name), b.stack(name))
        np.testing.assert_array_equal([r.estimate for r in a.records], [r.estimate for r in b.records])


def test_sequential_trials_equal_run_ailc_for_linear_plants() -> None:
    base = with_overrides(from_dict(_tiny()).base_config, {"plant.kind": "linear"})
    cfgs = [with_overrides(base, {"plant.zeta": z}) for z in (0.1, 0.4)]
    alone = [build(c).run() for c in cfgs]
    exps = [build(c) for c in cfgs]
    together = run_lockstep([e.stepper() for e in exps], SequentialTrials([e.plant for e in exps]))
    for a, b in zip(alone, together, strict=True):
        np.testing.assert_array_equal(a.stack("y"), b.stack("y"))


def test_run_chunk_row_equals_the_run_of_its_config() -> None:
    spec = from_dict(_tiny())
    run_rows, trial_rows = run_chunk(spec.to_dict(), [5, 2])
    assert [r["run"] for r in run_rows] == [5, 2]
    sol = build(spec.config(spec.expand()[5])).run()
    assert run_rows[0]["status"] == sol.status.value
    assert run_rows[0]["rms_final"] == sol.records[-1].rms_error
    assert run_rows[0]["zeta_hat"] == sol.records[-1].estimate[0]
    mine = [t for t in trial_rows if t["run"] == 5]
    assert [t["rms_error"] for t in mine] == [r.rms_error for r in sol.records]
    assert "trial_seconds" not in mine[0]  # wall times would make tables executor-dependent


# --- executors, storage, resume ------------------------------------------------------------


@pytest.mark.slow
def test_dask_local_gives_the_local_pool_table(tmp_path: Path) -> None:
    pytest.importorskip("distributed")
    spec = from_dict(_tiny())
    run_sweep(spec, tmp_path / "pool", workers=2, chunk_size=3, progress=False)
    run_sweep(spec, tmp_path / "dask", workers=2, chunk_size=2, dask="local", progress=False)
    a = SweepStore(tmp_path / "pool").finalize()
    b = SweepStore(tmp_path / "dask").finalize()
    assert a[0].num_rows == 8 and a[1].num_rows == 8 * 3
    _same_tables(a[0], b[0])
    _same_tables(a[1], b[1])


@pytest.mark.slow
def test_killed_sweep_resumes_to_the_uninterrupted_table(tmp_path: Path) -> None:
    spec_path = tmp_path / "tiny.toml"
    spec_path.write_text(
        'name = "tiny"\nbase = "paper-case1"\nrepetitions = 2\nseed = 7\n'
        '[set]\n"trial.duration" = 4.0\n"trial.iterations" = 2\n"plant.noise_std" = 1e-4\n'
        '[[axis]]\nkey = "controller.zeta0"\nvalues = [0.1, 5.0]\n'
        '[[axis]]\nkey = "controller.mode"\nvalues = ["ailc", "ilc"]\n'
        '[[axis]]\nkey = "plant.omega_n"\nuniform = [0.15, 0.3]\n'
    )
    out = tmp_path / "killed"
    env = {**os.environ, "PYTHONPATH": str(SRC) + os.pathsep + os.environ.get("PYTHONPATH", ""), "CI": "true"}
    cmd = [sys.executable, "-m", "ailc_mj", "sweep", str(spec_path), "--out", str(out), "--workers", "1"]
    proc = subprocess.Popen([*cmd, "--chunk-size", "1"], env=env, start_new_session=True)
    try:
        deadline = time.monotonic() + 120
        while len(list((out / "parts").glob("runs-*.parquet"))) < 2:
            assert proc.poll() is None, "the sweep ended before it could be killed"
            assert time.monotonic() < deadline, "no chunk finished in time"
            time.sleep(0.05)
    finally:
        os.killpg(proc.pid, signal.SIGKILL)  # the sweep and its pool: the group we started
        proc.wait()
    store = SweepStore(out)
    done = store.done_runs()
    assert 2 <= len(done) < 8
    assert main(["sweep", str(spec_path), "--out", str(out), "--resume", "--workers", "2", "--no-figures"]) == 0
    full = tmp_path / "full"
    assert main(["sweep", str(spec_path), "--out", str(full), "--workers", "2", "--no-figures"]) == 0
    a, b = read_tables(out), read_tables(full)
    _same_tables(a[0], b[0])
    _same_tables(a[1], b[1])
    # resuming a finished sweep runs nothing and changes nothing
    assert main(["sweep", str(spec_path), "--out", str(full), "--resume", "--no-figures"]) == 0
    _same_tables(read_tables(full)[0], b[0])


@pytest.mark.slow
def test_output_dir_guards(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    spec = from_dict(_tiny(repetitions=1, axis=TINY["axis"][:1]))
    run_sweep(spec, tmp_path / "s", workers=1, progress=False)
    with pytest.raises(
        OutputDirError, match=r"already holds an ailc_mj sweep .*; --resume continues it, --force replaces"
    ):
        run_sweep(spec, tmp_path / "s", workers=1, progress=False)
    other = from_dict(_tiny(repetitions=1, axis=TINY["axis"][1:2]))
    with pytest.raises(SweepDirError, match="the spec differs"):
        run_sweep(other, tmp_path / "s", workers=1, resume=True, progress=False)
    (tmp_path / "mine").mkdir()
    (tmp_path / "mine" / "notes.txt").write_text("x")
    with pytest.raises(OutputDirError, match="holds no ailc_mj sweep; choose a new or empty directory"):
        run_sweep(spec, tmp_path / "mine", workers=1, force=True, progress=False)
    assert sorted(p.name for p in (tmp_path / "mine").iterdir()) == ["notes.txt"]
    with pytest.raises(ValueError, match="workers must be an integer >= 1, got 0"):
        run_sweep(spec, tmp_path / "w", workers=0, progress=False)
    (tmp_path / "bad.toml").write_text('base = "paper-case1"\nrepetitions = -1\n')
    assert main(["sweep", str(tmp_path / "bad.toml"), "--out", str(tmp_path / "x")]) == 2
    assert "repetitions must be an integer >= 1, got -1" in capsys.readouterr().err


@pytest.mark.slow
def test_resume_into_a_new_directory_runs_the_sweep(tmp_path: Path) -> None:
    spec = from_dict(_tiny(repetitions=1, axis=TINY["axis"][:1]))
    report = run_sweep(spec, tmp_path / "new", workers=1, resume=True, progress=False)
    assert report.runs == 2 and report.skipped == 0


@pytest.mark.slow
def test_force_replaces_a_sweep_only_once_its_first_chunk_is_stored(tmp_path: Path) -> None:
    spec = from_dict(_tiny(repetitions=1, axis=TINY["axis"][:1]))
    out = tmp_path / "s"
    run_sweep(spec, out, workers=1, progress=False)
    before = {p: p.read_bytes() for p in sorted(out.rglob("*")) if p.is_file()}
    bad = from_dict(_tiny(repetitions=1, axis=[{"key": "plant.model", "values": [str(tmp_path / "none.xml")]}]))
    with pytest.raises(ValueError, match="does not exist"):  # the run fails in its worker: no chunk
        run_sweep(bad, out, workers=1, force=True, progress=False)
    assert {p: p.read_bytes() for p in sorted(out.rglob("*")) if p.is_file()} == before
    other = from_dict(_tiny(repetitions=1, axis=TINY["axis"][1:2]))
    run_sweep(other, out, workers=1, force=True, progress=False)
    runs, _ = SweepStore(out).finalize()
    assert runs is not None and runs.column("controller.mode").to_pylist() == ["ailc", "ilc"]


@pytest.mark.slow
def test_a_copied_part_is_counted_once(tmp_path: Path) -> None:
    spec = from_dict(_tiny(repetitions=1))
    out = tmp_path / "s"
    run_sweep(spec, out, workers=1, chunk_size=2, progress=False)
    finish_sweep(spec, out, figures=False)
    runs, trials = read_tables(out)
    md = (out / "summary.md").read_text()
    parts = out / "parts"
    for name in ("runs-000000.parquet", "trials-000000.parquet"):
        (parts / name.replace("000000", "000000 (copy)")).write_bytes((parts / name).read_bytes())
        (parts / name.replace("000000", "000099")).write_bytes((parts / name).read_bytes())
    finish_sweep(spec, out, figures=False)
    again = read_tables(out)
    _same_tables(again[0], runs)
    _same_tables(again[1], trials)
    assert runs.num_rows == 4
    assert (out / "summary.md").read_text() == md  # statistics over the 4 runs, not 8 or 12
    # a part with other results for the same runs: refused, not mixed in
    t = pa.Table.from_pylist(
        [{**r, "rms_final": 1.0} for r in pa.parquet.read_table(parts / "runs-000000.parquet").to_pylist()]
    )
    pa.parquet.write_table(t, parts / "runs-000099.parquet")
    with pytest.raises(SweepDirError, match="is in two parts with different results"):
        finish_sweep(spec, out, figures=False)


@pytest.mark.slow
def test_cli_sweep_writes_tables_summary_and_figures(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    spec_path = tmp_path / "map.toml"
    spec_path.write_text(
        'base = "paper-case1"\n[set]\n"trial.duration" = 4.0\n"trial.iterations" = 1\n'
        '[[axis]]\nkey = "controller.zeta0"\nlogspace = [0.1, 1.0, 2]\n'
        '[[axis]]\nkey = "controller.omega_n0"\nlogspace = [0.1, 1.0, 2]\n'
    )
    assert main(["sweep", str(spec_path), "--out", str(tmp_path / "o"), "--workers", "1"]) == 0
    assert "4 runs in" in capsys.readouterr().out
    runs, trials = read_tables(tmp_path / "o")
    assert runs.num_rows == 4 and trials.num_rows == 8
    md = (tmp_path / "o" / "summary.md").read_text()
    assert "## By mode and grid point" in md and "controller.omega_n0" in md and "| ailc | 0.1 | 0.1 | 1 |" in md
    for name in ("heatmap_rms_final", "heatmap_rms_ratio", "heatmap_frac_diverged"):
        assert (tmp_path / "o" / f"{name}.png").stat().st_size > 1000
    assert runs.column("status").to_pylist() == ["max_iterations"] * 4
    assert not (tmp_path / "o" / "heatmap_trials_to_converge.png").exists()  # no run converged: no empty map
    # the sweep's summary recording: one value per run on the timeline `run`, equal to the table
    from rerun.chunk import RrdReader

    logged: dict[str, dict[int, float]] = {}
    for chunk in RrdReader(tmp_path / "o" / "recording.rrd").stream().to_chunks():
        if chunk.is_static or not chunk.entity_path.startswith("/sweep/rms_"):
            continue
        rb = chunk.to_record_batch()
        col = next(n for n in rb.schema.names if n.endswith("scalars"))
        values = [v[0] if isinstance(v, list) else v for v in rb.column(col).to_pylist()]
        logged[chunk.entity_path] = dict(zip(rb.column("run").to_pylist(), values, strict=True))
    table = dict(zip(runs.column("run").to_pylist(), runs.column("rms_final").to_pylist(), strict=True))
    assert logged["/sweep/rms_final"] == table


# --- summary, progress ---------------------------------------------------------------------


def test_aggregate_fractions_and_medians() -> None:
    rows = [
        {"a": 1, "mode": "ailc", "status": "converged", "rms_final": 1.0, "id_error": 0.1},
        {"a": 1, "mode": "ailc", "status": "diverged", "rms_final": 3.0, "id_error": math.nan},
        {"a": 1, "mode": "ailc", "status": "converged", "rms_final": 2.0, "id_error": 0.3},
        {"a": 2, "mode": "ailc", "status": "max_iterations", "rms_final": 5.0, "id_error": 0.0},
    ]
    agg = aggregate(rows, ["a"])
    assert [g["a"] for g in agg] == [1, 2]
    assert agg[0]["n"] == 3
    assert agg[0]["frac_converged"] == pytest.approx(2 / 3) and agg[0]["frac_diverged"] == pytest.approx(1 / 3)
    assert agg[0]["median_rms_final"] == 2.0
    assert agg[0]["median_id_error"] == pytest.approx(0.2)  # NaN skipped
    assert math.isnan(agg[1]["median_trials_to_converge"])


def _mixed_table() -> list[dict[str, object]]:
    """The issue-8 case: AILC sigma_max 0.99, ILC 77.3; a pooled median would be 39.13, belonging to neither."""
    rows: list[dict[str, object]] = []
    for j in range(4):
        rows.append(
            {
                "run": j,
                "controller.zeta0": 0.5 * (1 + j % 2),
                "mode": "ailc",
                "status": "max_iterations",
                "rms_final": 0.7,
                "sigma_max": 0.99,
                "id_error": 1e-4 * (j + 1),
                "id_z": 1.0,
                "id_status": "converged",
                "id_rejected": 0,
            }
        )
    rows[3] |= {"id_status": "poor_fit", "id_error": 0.5, "id_z": 40.0, "id_rejected": 2}
    for j in range(4, 8):
        rows.append(
            {
                "run": j,
                "controller.zeta0": 0.5 * (1 + j % 2),
                "mode": "ilc",
                "status": "diverged",
                "rms_final": 150.0,
                "sigma_max": 77.3,
                "id_error": 99.0,
                "id_z": math.nan,
                "id_status": "fixed",
                "id_rejected": 0,
            }
        )
    return rows


def test_summary_is_per_mode_and_per_status_never_pooled() -> None:
    from ailc_mj.sweep.summary import id_status_table, summary_markdown

    rows = _mixed_table()
    by_mode = {g["mode"]: g for g in aggregate(rows, ["mode"])}
    assert by_mode["ailc"]["median_sigma_max"] == 0.99 and by_mode["ilc"]["median_sigma_max"] == 77.3
    # identification statistics only over runs that identify: ILC's 99 (its Phat0) never enters
    assert by_mode["ailc"]["median_id_error"] == pytest.approx(2.5e-4) and by_mode["ailc"]["n_identify"] == 4
    assert math.isnan(by_mode["ilc"]["median_id_error"]) and by_mode["ilc"]["n_identify"] == 0
    ids = {r["id_status"]: r for r in id_status_table(rows)}
    assert set(ids) == {"converged", "poor_fit"}  # no "fixed" row: ILC does not identify
    assert ids["converged"]["n"] == 3 and ids["converged"]["median_id_error"] == pytest.approx(2e-4)
    assert ids["poor_fit"]["n_id_z_gt_5"] == 1 and ids["poor_fit"]["runs_with_rejected"] == 1
    spec = from_dict(
        {
            "name": "mixed",
            "base": "paper-case1",
            "axis": [
                {"key": "controller.zeta0", "values": [0.5, 1.0]},
                {"key": "controller.mode", "values": ["ailc", "ilc"]},
            ],
        }
    )
    md = summary_markdown(spec, rows, command=["ailc-mj", "sweep", "mixed.toml", "--out", "o"])
    assert "made by `ailc-mj sweep mixed.toml --out o` with ailc_mj" in md
    # the versions its last bits depend on
    assert f"numpy {np.__version__}, scipy {scipy.__version__}, mujoco {mujoco.__version__}" in md
    assert "39.13" not in md and "0.99" in md and "77.3" in md
    by_status = md[md.index("## By mode and run status") : md.index("## Identification")]
    assert "| ailc | max_iterations | 4 |" in by_status and "| ilc | diverged | 4 |" in by_status
    assert "## By mode and `controller.zeta0`" in md and "## By mode and `controller.mode`" not in md


def test_log_bins_count_what_lies_outside_and_keep_an_outlier_apart() -> None:
    from ailc_mj.figures import log_bins

    rng = np.random.default_rng(0)
    cluster = 1e-4 * np.exp(rng.normal(0.0, 0.3, 199))
    b = log_bins(np.append(cluster, 50.0))
    counts, _ = np.histogram(b.inside, b.edges)
    assert b.outside == 0 and counts.sum() == 200
    assert counts[np.searchsorted(b.edges, 50.0) - 1] == 1  # the outlier has a bar of its own
    assert counts.max() < 199  # linear bins would put 199 of 200 into one bar
    b = log_bins([1e-4, -2e-4, 0.0, math.nan, math.inf, 1e-30, 3.0], max_decades=12)
    assert (b.below, b.zeros, b.nonfinite) == (1, 1, 2)  # 1e-30 is 30 decades below 3
    assert b.edges[0] == pytest.approx(1e-11) and b.edges[-1] == pytest.approx(10.0)
    assert b.inside.size == 3


def test_id_error_histogram_states_the_outside_count() -> None:
    import matplotlib.pyplot as plt

    from ailc_mj.figures import id_error_histogram

    rows = [{"id_error_zeta": v, "id_error_omega_n": v} for v in (1e-4, -3e-4, 0.0, math.nan, 40.0)]
    fig = id_error_histogram(rows)
    notes = [t.get_text() for ax in fig.axes for t in ax.texts]
    assert len(notes) == 2 and all("5 runs, 3 plotted" in n and "1 exactly 0, 1 not finite" in n for n in notes)
    assert all(ax.get_xscale() == "log" for ax in fig.axes)
    plt.close(fig)


def test_ci_is_detected_by_the_command_line_only(monkeypatch: pytest.MonkeyPatch) -> None:
    """The command line reads CI (no per-trial lines, no progress bar); the library takes flags:
    no module outside ailc_mj.cli reads the environment for what to do."""
    import inspect

    from ailc_mj.cli.commands import in_ci

    monkeypatch.delenv("CI", raising=False)
    assert not in_ci()
    for value in ("1", "true", "YES"):
        monkeypatch.setenv("CI", value)
        assert in_ci()
    assert inspect.signature(run_sweep).parameters["progress"].default is False
    src = SRC / "ailc_mj"
    readers = [p for p in src.rglob("*.py") if "os.environ" in p.read_text() and "cli" not in p.relative_to(src).parts]
    assert sorted(p.relative_to(src).as_posix() for p in readers) == ["sweep/executors.py"]  # sets BLAS threads


def test_contacts_are_skipped_only_where_none_can_happen(model_path: Path, tmp_path: Path) -> None:
    import mujoco

    from ailc_mj.plant.mujoco import MujocoPlant

    plant = MujocoPlant(model_path, dt=0.01)
    assert plant.mj_model.opt.disableflags & mujoco.mjtDisableBit.mjDSBL_CONTACT
    # the same rollout with collision detection on: bit-identical (no contact was possible)
    u = np.sin(np.linspace(0.0, 20.0, 300))
    fast = plant.run_trial(u, x0=np.array([0.1, 0.0]), rng=np.random.default_rng(0))
    plant.mj_model.opt.disableflags &= ~int(mujoco.mjtDisableBit.mjDSBL_CONTACT)
    full = plant.run_trial(u, x0=np.array([0.1, 0.0]), rng=np.random.default_rng(0))
    np.testing.assert_array_equal(fast.y, full.y)
    # a slider whose box may touch the floor is not the linear slider: refused (issue 8)
    from ailc_mj.plant.mujoco import PlantConfigError

    touching = tmp_path / "touch.xml"
    touching.write_text(model_path.read_text().replace('contype="0" conaffinity="0"', 'contype="1" conaffinity="1"'))
    with pytest.raises(PlantConfigError, match="'floor' and 'mass' can collide"):
        MujocoPlant(touching, dt=0.01)
