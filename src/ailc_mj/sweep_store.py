"""A sweep on disk: Parquet tables written chunk by chunk, so a killed sweep keeps its runs.

Layout of a sweep directory::

    sweep.json              the spec (plain data) and the format marker
    parts/runs-RRRRRR.parquet     one row per run of one finished chunk (RRRRRR: its first run)
    parts/trials-RRRRRR.parquet   one row per trial of the same chunk
    runs.parquet            every finished run, sorted by run (rebuilt from the parts)
    trials.parquet          every finished trial, sorted by (run, k)
    summary.md              aggregated statistics

A chunk's trials part is written before its runs part, each atomically (temp file and
rename): a runs part on disk means the chunk is complete. ``--resume`` reads the runs parts,
skips those runs and deletes orphan trials parts. Row conventions follow
:mod:`ailc_mj.loop`: trial row ``k`` of run ``r`` is trial ``k`` (input ``U_k``, error
``e_k``), with the estimate and certificate used to compute ``U_(k+1)``.
"""

from __future__ import annotations

import json
import math
import os
import tempfile
from collections.abc import Iterable
from pathlib import Path
from typing import Any

import pyarrow as pa
import pyarrow.parquet as pq

MARKER = "ailc_mj sweep"
MANIFEST = "sweep.json"
Row = dict[str, Any]


class SweepDirError(ValueError):
    """The sweep's output directory cannot be used as asked."""


def _atomic(path: Path, write: Any) -> None:
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    os.close(fd)
    try:
        write(tmp)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def _table(rows: list[Row]) -> pa.Table:
    return pa.Table.from_pylist([{k: (math.nan if v is None else v) for k, v in r.items()} for r in rows])


def write_table(path: Path, rows: list[Row]) -> None:
    """Write ``rows`` (one dict per row) as a Parquet file, atomically."""
    table = _table(rows)
    _atomic(path, lambda tmp: pq.write_table(table, tmp))


class SweepStore:
    """The sweep directory ``out`` (see the module docstring)."""

    def __init__(self, out: str | Path) -> None:
        self.out = Path(out)
        self.parts = self.out / "parts"

    def prepare(self, spec: dict[str, Any], *, resume: bool, force: bool = False) -> set[int]:
        """Create the directory (or check it for ``resume``); returns the runs already done."""
        manifest = self.out / MANIFEST
        if self.out.exists() and not self.out.is_dir():
            raise SweepDirError(f"--out {str(self.out)!r} exists and is not a directory")
        existing = self.out.is_dir() and any(self.out.iterdir())
        if resume:
            if not manifest.is_file():
                raise SweepDirError(f"cannot resume: {str(self.out)!r} holds no sweep ({MANIFEST} missing)")
            old = json.loads(manifest.read_text())
            if old.get("spec") != spec:
                raise SweepDirError(
                    f"cannot resume: the spec differs from the one in {str(manifest)!r}; use a new --out"
                )
            return self.done_runs()
        if existing and not force:
            raise SweepDirError(
                f"--out {str(self.out)!r} is not empty; pass --resume to continue the sweep there, "
                "--force to overwrite, or choose another directory"
            )
        self.parts.mkdir(parents=True, exist_ok=True)
        for old in self.parts.glob("*.parquet"):
            old.unlink()
        for name in ("runs.parquet", "trials.parquet", "summary.md"):
            (self.out / name).unlink(missing_ok=True)
        _atomic(manifest, lambda tmp: Path(tmp).write_text(json.dumps({"format": MARKER, "spec": spec}, indent=2)))
        return set()

    def done_runs(self) -> set[int]:
        """Runs whose chunk finished; orphan trials parts (their chunk died) are removed."""
        self.parts.mkdir(parents=True, exist_ok=True)
        done: set[int] = set()
        finished = set()
        for f in self.parts.glob("runs-*.parquet"):
            done.update(pq.read_table(f, columns=["run"]).column("run").to_pylist())
            finished.add(f.name.removeprefix("runs-"))
        for f in self.parts.glob("trials-*.parquet"):
            if f.name.removeprefix("trials-") not in finished:
                f.unlink()
        return done

    def write_chunk(self, runs: list[Row], trials: list[Row]) -> None:
        """Store one finished chunk: trials part first, then the runs part that commits it."""
        if not runs:
            return
        tag = f"{min(r['run'] for r in runs):06d}.parquet"
        if trials:
            write_table(self.parts / f"trials-{tag}", trials)
        write_table(self.parts / f"runs-{tag}", runs)

    def _gather(self, prefix: str, sort: list[tuple[str, str]]) -> pa.Table | None:
        files = sorted(self.parts.glob(f"{prefix}-*.parquet"))
        if prefix == "trials":
            committed = {f.name.removeprefix("runs-") for f in self.parts.glob("runs-*.parquet")}
            files = [f for f in files if f.name.removeprefix("trials-") in committed]
        if not files:
            return None
        table = pa.concat_tables([pq.read_table(f) for f in files], promote_options="default")
        return table.sort_by(sort)

    def finalize(self) -> tuple[pa.Table | None, pa.Table | None]:
        """Rebuild ``runs.parquet`` and ``trials.parquet`` from the parts; returns both tables."""
        runs = self._gather("runs", [("run", "ascending")])
        trials = self._gather("trials", [("run", "ascending"), ("k", "ascending")])
        for name, table in (("runs.parquet", runs), ("trials.parquet", trials)):
            if table is not None:
                _atomic(self.out / name, lambda tmp, t=table: pq.write_table(t, tmp))
        return runs, trials


def read_tables(out: str | Path) -> tuple[pa.Table, pa.Table]:
    """``runs.parquet`` and ``trials.parquet`` of a finished sweep directory."""
    out = Path(out)
    for name in ("runs.parquet", "trials.parquet"):
        if not (out / name).is_file():
            raise SweepDirError(f"{str(out)!r} holds no {name}; run (or --resume) the sweep first")
    return pq.read_table(out / "runs.parquet"), pq.read_table(out / "trials.parquet")


def rows(table: pa.Table | None) -> list[Row]:
    """The table as a list of row dicts (empty for None)."""
    return [] if table is None else table.to_pylist()


def columns(table: pa.Table, names: Iterable[str] | None = None) -> dict[str, list[Any]]:
    """The table as plain column lists."""
    data = table.to_pydict()
    return data if names is None else {n: data[n] for n in names}


__all__ = ["SweepDirError", "SweepStore", "columns", "read_tables", "rows", "write_table"]
