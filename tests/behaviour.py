"""The fixtures of "behaviour identical" (issue 10): what the command line writes, as plain data.

Made before the layout of issue 10 moved any file, and compared after every step by
``tests/test_behaviour.py``: the same commands must write the same numbers. What is kept:

- ``reproduce.json``: every number of ``ailc-mj reproduce``'s ``report.md`` (in order, as
  printed), without its provenance sentence (the command, version, commit, date and wall time
  are the only things a report may change); for every run directory the ``summary.json``
  without the wall times of each trial, and the SHA-256 of every array of ``trials.npz``
  (every sample of U, Y, E, position, velocity, the reference and the best input);
  ``case1-ilc-long.json`` the same way.
- ``sweep_<name>.json``: the rows of ``runs.parquet`` and ``trials.parquet`` of
  ``ailc-mj sweep`` of ``scripts/sweeps/robustness_map.toml`` and of the three specs beside
  this file (MuJoCo runs in lock step with noise and a random axis; every law with the
  Q-filter's paddings and placements; every law without it, identifying from all trials with an
  estimated initial state), plus the sweep's ``summary.md`` numbers (provenance removed).

Every number is compared exactly on the numerics the fixtures were written with
(``fixtures/numerics.json``; ``numerics.py`` says what that holds and how other machines
compare): the code is deterministic (seeded per trial, BLAS run single-threaded in the
sweep's workers and cut into single-threaded chunks elsewhere), so a refactoring that changes
no computation changes no bit. Floats are kept as ``repr`` in JSON (exact round trip); NaN as
``NaN``.

    python tests/behaviour.py --write      # regenerate the fixtures (and numerics.json) from the current code
    python tests/behaviour.py --write-old  # the directories to resume (see write_old)

Every fixture set (these, ``--write-old``'s and ``fixtures/sweep_tiny_before.json``) must be
written on the same numerics. Session 5 wrote them all on its machine with the code they
stand for, each from a git worktree of its commit: ``--write`` at 2f75a57 (before the move),
``--write-old`` at 5650bde, the sweep tables at e63f62a; today's code gave the same bits.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import re
import subprocess
import sys
import tempfile
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
FIXTURES = Path(__file__).resolve().parent / "fixtures" / "behaviour"
SWEEPS = {
    "robustness_map": ROOT / "scripts" / "sweeps" / "robustness_map.toml",
    "grid": FIXTURES / "sweep_grid.toml",
    "laws": FIXTURES / "sweep_laws.toml",
    "nofilter": FIXTURES / "sweep_nofilter.toml",
}
WALL_TIMES = ("trial_seconds", "controller_seconds")
# Issue 11 added to every row of summary.json the estimates keyed by the parameters' names
# (``params``, ``std_errors``: for the slider the same floats as zeta_hat .. omega_n_se, which
# are compared); rows are compared without them, so the fixtures of before stay the reference.
ADDED_ROW_KEYS = ("params", "std_errors")
# "This report was made by `CMD` with ailc_mj V at commit C on DATE in S s." and the sweep
# summary's "This summary was made by ..." / "This invocation ran N of them in S s wall on W worker(s)."
_PROVENANCE = re.compile(r"This (report|summary) was (made by|made through).*?(?= Plant:|\n)")
_INVOCATION = re.compile(r"This invocation ran \d+ of them in [0-9.]+ s wall[^.]*\.")
_NUMBER = re.compile(r"[-+]?(?:\d+\.\d*|\.\d+|\d+)(?:[eE][-+]?\d+)?|\bnan\b|\binf\b")


def _cli(*args: str, cwd: Path) -> None:
    env = {**os.environ, "OPENBLAS_NUM_THREADS": "1", "CI": ""}
    proc = subprocess.run(
        [sys.executable, "-m", "ailc_mj", *args], cwd=cwd, env=env, capture_output=True, text=True, timeout=600
    )
    if proc.returncode != 0:
        raise RuntimeError(f"ailc-mj {' '.join(args)} exited {proc.returncode}: {proc.stderr}")


def numbers(text: str) -> list[str]:
    """Every number of a markdown text, as printed, its provenance sentences left out."""
    text = _INVOCATION.sub("", _PROVENANCE.sub("", text))
    return _NUMBER.findall(text)


def _array_hashes(path: Path) -> dict[str, str]:
    """dtype, shape and SHA-256 of every array of an npz file but the wall times."""
    import numpy as np

    with np.load(path, allow_pickle=False) as z:
        return {
            name: f"{z[name].dtype.str}{list(z[name].shape)}:"
            + hashlib.sha256(np.ascontiguousarray(z[name]).tobytes()).hexdigest()
            for name in sorted(z.files)
            if name not in WALL_TIMES
        }


def _without_wall_times(summary: dict[str, Any]) -> dict[str, Any]:
    rows = [{k: v for k, v in r.items() if k not in WALL_TIMES + ADDED_ROW_KEYS} for r in summary.get("iterations", [])]
    return {**summary, "iterations": rows}


def reproduce_figures(work: Path) -> dict[str, Any]:
    """``ailc-mj reproduce --no-record`` in ``work``: the report's numbers, every run's summary and arrays."""
    _cli("reproduce", "--out", "rep", "--no-record", "--quiet", cwd=work)
    rep = work / "rep"
    runs = {}
    for d in sorted(p for p in rep.iterdir() if p.is_dir() and (p / "summary.json").is_file()):
        runs[d.name] = {
            "summary": _without_wall_times(json.loads((d / "summary.json").read_text())),
            "trials.npz": _array_hashes(d / "trials.npz"),
            "reference.npz": _array_hashes(d / "reference.npz"),
            "config.json": json.loads((d / "config.json").read_text()),
        }
    long = json.loads((rep / "case1-ilc-long.json").read_text())
    return {
        "report_numbers": numbers((rep / "report.md").read_text()),
        "runs": runs,
        "long": _without_wall_times(long),
    }


def sweep_figures(spec: Path, work: Path) -> dict[str, Any]:
    """``ailc-mj sweep SPEC --workers 2`` in ``work``: its two tables as rows, its summary's numbers."""
    import pyarrow.parquet as pq

    _cli("sweep", str(spec), "--out", "sw", "--workers", "2", "--no-figures", cwd=work)
    out = work / "sw"
    return {
        "runs": pq.read_table(out / "runs.parquet").to_pylist(),
        "trials": pq.read_table(out / "trials.parquet").to_pylist(),
        "summary_numbers": numbers((out / "summary.md").read_text()),
        "manifest": json.loads((out / "sweep.json").read_text()),
    }


def canonical(data: Any) -> str:
    """JSON with exact floats (``repr``) and NaN; what the fixtures are stored as and compared in."""
    return json.dumps(_portable(data), indent=1, sort_keys=True, allow_nan=True) + "\n"


def _portable(obj: Any) -> Any:
    # paths of this machine (the sweep manifest's base_dir, a config's sources) are not behaviour
    if isinstance(obj, dict):
        return {k: ("<path>" if k in ("base_dir", "sources") else _portable(v)) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [_portable(v) for v in obj]
    if isinstance(obj, float) and math.isnan(obj):
        return math.nan
    return obj


def fixture_path(name: str) -> Path:
    return FIXTURES / f"{name}.json"


def current(name: str) -> str:
    """The fixture ``name`` ("reproduce" or "sweep_<key>") computed from the current code."""
    with tempfile.TemporaryDirectory(prefix="ailc_mj_behaviour_") as tmp:
        work = Path(tmp)
        if name == "reproduce":
            return canonical(reproduce_figures(work))
        return canonical(sweep_figures(SWEEPS[name.removeprefix("sweep_")], work))


NAMES = ("reproduce", *(f"sweep_{k}" for k in SWEEPS))
# not comparable across numerics: the summary's numbers are percentiles of the tables' columns
# (compared), among them z-scores of rounding-level errors
NOT_ACROSS_NUMERICS = ("summary_numbers",)


# --- directories written before the move, to be resumed after it ---------------------------------
# A MuJoCo run (N = 100, noise) interrupted by Ctrl-C after trial 1, and the fixture-grid sweep
# with the parts of its first two chunks only (what a sweep killed after two chunks leaves).
# ``old_run/`` and ``old_sweep/`` beside this module were written by ``--write-old`` on the code
# before issue 10's move; the test resumes copies of them and compares with the uninterrupted
# results kept in ``old_run.json`` / ``old_sweep.json``.
OLD_RUN_TOML = """\
preset = "paper-case1"
[plant]
noise_std = 1e-4
[controller]
lam = 0.5
[trial]
duration = 1.0
iterations = 4
seed = 3
"""


def run_figures(run: Path) -> dict[str, Any]:
    """A finished run directory as plain data: summary (no wall times), array hashes, trial files."""
    return {
        "summary": _without_wall_times(json.loads((run / "summary.json").read_text())),
        "trials.npz": _array_hashes(run / "trials.npz"),
        "trial_files": {f.name: _array_hashes(f) for f in sorted((run / "trials").glob("k*.npz"))},
    }


def write_old(work: Path) -> None:
    """Write ``old_run/``, ``old_sweep/`` and their uninterrupted results (the code of the day)."""
    import shutil

    (work / "exp.toml").write_text(OLD_RUN_TOML)
    _cli("run", "--config", "exp.toml", "--out", "full", "--quiet", "--no-record", cwd=work)
    (FIXTURES / "old_run.json").write_text(canonical(run_figures(work / "full")))
    # interrupted after trial 1: a child that raises KeyboardInterrupt in the observer of trial 1
    code = (
        "import sys, ailc_mj.cli as cli, ailc_mj.cli.run as cli_run\n"
        "class Stop:\n"
        "    def on_trial(self, r):\n"
        "        if r.k == 1: raise KeyboardInterrupt\n"
        "obs = cli_run.run_observers\n"
        "cli_run.run_observers = lambda *a, **k: [*obs(*a, **k), Stop()]\n"
        "sys.exit(cli.main(sys.argv[1:]))\n"
    )
    args = ["run", "--config", "exp.toml", "--out", "old_run", "--quiet", "--no-record"]
    proc = subprocess.run([sys.executable, "-c", code, *args], cwd=work, capture_output=True, text=True)
    assert proc.returncode == 130, proc.stderr
    shutil.rmtree(FIXTURES / "old_run", ignore_errors=True)
    shutil.copytree(work / "old_run", FIXTURES / "old_run")

    spec = SWEEPS["grid"]
    _cli("sweep", str(spec), "--out", "sw", "--workers", "1", "--chunk-size", "2", "--no-figures", cwd=work)
    (FIXTURES / "old_sweep.json").write_text(canonical(sweep_tables(work / "sw")))
    parts = sorted((work / "sw" / "parts").iterdir())
    for f in parts:
        if not f.name.endswith(("-000000.parquet", "-000002.parquet")):
            f.unlink()
    for name in ("runs.parquet", "trials.parquet", "summary.md", "recording.rrd"):
        (work / "sw" / name).unlink(missing_ok=True)
    shutil.rmtree(FIXTURES / "old_sweep", ignore_errors=True)
    shutil.copytree(work / "sw", FIXTURES / "old_sweep")


def sweep_tables(out: Path) -> dict[str, Any]:
    import pyarrow.parquet as pq

    return {
        "runs": pq.read_table(out / "runs.parquet").to_pylist(),
        "trials": pq.read_table(out / "trials.parquet").to_pylist(),
    }


def resume_old_run(work: Path) -> str:
    """Resume a copy of ``old_run/`` in ``work``; the finished run as canonical data."""
    import shutil

    shutil.copytree(FIXTURES / "old_run", work / "old_run")
    _cli("run", "--resume", "old_run", "--quiet", "--no-record", cwd=work)
    return canonical(run_figures(work / "old_run"))


def resume_old_sweep(work: Path) -> str:
    """Resume a copy of ``old_sweep/`` in ``work`` (its manifest's spec folder set to the copy's)."""
    import shutil

    shutil.copytree(FIXTURES / "old_sweep", work / "sw")
    spec_dir = work / "spec"
    spec_dir.mkdir()
    spec = spec_dir / SWEEPS["grid"].name
    shutil.copy(SWEEPS["grid"], spec)
    manifest = work / "sw" / "sweep.json"
    data = json.loads(manifest.read_text())
    data["spec"]["base_dir"] = str(spec_dir.resolve())  # where the spec is now: not behaviour
    manifest.write_text(json.dumps(data, indent=2))
    _cli("sweep", str(spec), "--out", "sw", "--workers", "1", "--chunk-size", "2", "--no-figures", "--resume", cwd=work)
    return canonical(sweep_tables(work / "sw"))


def main(argv: list[str]) -> int:
    if argv == ["--write"]:
        for name in NAMES:
            fixture_path(name).write_text(current(name))
            print(f"wrote {fixture_path(name).relative_to(ROOT)}")
        import numerics

        numerics.REFERENCE.write_text(json.dumps(numerics.fingerprint(), indent=1) + "\n")
        print(f"wrote {numerics.REFERENCE.relative_to(ROOT)} (write the other fixture sets on this machine too)")
        return 0
    if argv == ["--write-old"]:
        with tempfile.TemporaryDirectory(prefix="ailc_mj_behaviour_") as tmp:
            write_old(Path(tmp))
        print(f"wrote {FIXTURES.relative_to(ROOT)}/old_run/, old_sweep/ and their results")
        return 0
    print(__doc__)
    return 2


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
