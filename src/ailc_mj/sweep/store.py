"""A sweep on disk: Parquet tables written chunk by chunk, so a killed sweep keeps its runs.

Layout of a sweep directory::

    sweep.json              the spec (plain data) and the format marker
    parts/runs-RRRRRR.parquet     one row per run of one finished chunk (RRRRRR: its first run)
    parts/trials-RRRRRR.parquet   one row per trial of the same chunk
    runs.parquet            every finished run, sorted by run (rebuilt from the parts)
    trials.parquet          every finished trial, sorted by (run, k)
    summary.md              aggregated statistics

The directory follows the rule of :mod:`ailc_mj.io.rundir`, like a run's: a new directory is
created; an existing sweep is continued only with ``--resume`` (same spec) and replaced
only with ``--force`` (the old sweep stays until the new one's first chunk is stored);
anything else is refused; a lock keeps a second sweep out while one runs.

A chunk's trials part is written before its runs part, each atomically (temp file and
rename): a runs part on disk means the chunk is complete. ``--resume`` reads the runs parts,
skips those runs and deletes orphan trials parts. Only files named exactly
``runs-RRRRRR.parquet`` / ``trials-RRRRRR.parquet`` are parts, and a run is counted once
even if it appears in two parts (a copied part file): the first part holding it, by name,
owns it and its trials; two parts with different results for one run are refused. Row
conventions follow :mod:`ailc_mj._types`: trial row ``k`` of run ``r`` is trial ``k`` (input
``U_k``, error ``e_k``), with the estimate and certificate used to compute ``U_(k+1)``.
"""

from __future__ import annotations

import json
import math
import os
import re
from collections.abc import Iterable
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ..io import OutputDir, OutputDirError, atomic_path
from .spec import Row

if TYPE_CHECKING:
    import pyarrow as pa

# pyarrow (~0.12 s to import) is imported where a table is made or read, not with the module:
# the sweep's main process opens its directory and starts its workers before it needs it (the
# runner preloads it while they start).

MARKER = "ailc_mj sweep"
MANIFEST = "sweep.json"
_PART = re.compile(r"^(runs|trials)-(\d{6,})\.parquet$")


class SweepDirError(OutputDirError):
    """The sweep's output directory cannot be used as asked."""


def _table(rows: list[Row]) -> pa.Table:
    import pyarrow as pa

    return pa.Table.from_pylist([{k: (math.nan if v is None else v) for k, v in r.items()} for r in rows])


def write_table(path: Path, rows: list[Row]) -> None:
    """Write ``rows`` (one dict per row) as a Parquet file, atomically."""
    import pyarrow.parquet as pq

    table = _table(rows)
    with atomic_path(path) as tmp:
        pq.write_table(table, tmp)


def _same(a: Any, b: Any) -> bool:
    return a == b or (isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b))


def _read(f: Path, read: Any) -> Any:
    """``read(f)`` (a Parquet reader); a part that is not readable Parquet is one line naming it."""
    import pyarrow as pa

    try:
        return read(f)
    except (OSError, pa.ArrowException) as exc:
        first = " ".join(str(exc).split()) or type(exc).__name__
        also = f" and {f.name.replace('trials-', 'runs-', 1)}" if f.name.startswith("trials-") else ""
        raise SweepDirError(
            f"{str(f)!r} is not a readable Parquet part ({first}); delete it{also} to run its chunk again"
        ) from None


def sweep_state(path: Path) -> str:
    """`` (N runs stored)`` for messages about the sweep in ``path``."""
    parts = path / "parts"
    n = sum(1 for f in parts.iterdir() if _PART.match(f.name) and f.name.startswith("runs-")) if parts.is_dir() else 0
    return f" ({n} chunk{'s' if n != 1 else ''} stored)"


class SweepStore:
    """The sweep directory ``out`` (see the module docstring).

    :meth:`prepare` opens it for writing (the rule, the lock; the lock is held until
    :meth:`close`); the reading methods work on any sweep directory.
    """

    def __init__(self, out: str | os.PathLike[str]) -> None:
        self.out = Path(out)
        self.dir: OutputDir | None = None

    @property
    def parts(self) -> Path:
        """Where parts go now (the staging area of a replacement until its first chunk)."""
        return (self.dir.target if self.dir is not None else self.out) / "parts"

    def prepare(self, spec: dict[str, Any], *, resume: bool, force: bool = False) -> set[int]:
        """Open the directory for this sweep (see the module docstring); returns the runs already done.

        What can refuse a resume (the manifest, the spec, the part files) is checked before
        the lock is taken (:meth:`ailc_mj.io.rundir.OutputDir.check`): a refusal changes nothing.
        """
        od = OutputDir.open(
            self.out,
            kind="sweep",
            resume=resume,
            force=force,
            command="ailc-mj sweep",
            state=sweep_state,
            validate=lambda path, mode: self._check_resume(spec) if mode == "resume" else None,
        )
        try:
            self.dir = od
            od.clean()
            if od.mode == "resume":
                return self.done_runs()
            self.parts.mkdir(parents=True, exist_ok=True)
            text = json.dumps({"format": MARKER, "spec": spec}, indent=2)
            with atomic_path(od.target / MANIFEST) as tmp:
                tmp.write_text(text)
            od.start()
            return set()
        except BaseException:
            self.dir = None
            od.abort()
            od.close()
            raise

    def _check_resume(self, spec: dict[str, Any]) -> None:
        """Refuse (read-only) a sweep directory that ``spec`` cannot continue."""
        import pyarrow.parquet as pq

        manifest = self.out / MANIFEST
        try:
            old = json.loads(manifest.read_text())
        except (OSError, ValueError, UnicodeDecodeError) as exc:
            raise SweepDirError(f"cannot resume: {str(manifest)!r} is not readable ({exc})") from None
        if not isinstance(old, dict) or old.get("spec") != spec:
            raise SweepDirError(
                f"cannot resume: the spec differs from the one in {str(manifest)!r}; "
                "use a new --out or --force to replace the sweep"
            )
        self._owners()
        runs = self._part_files("runs")
        for tag, f in self._part_files("trials").items():
            if tag in runs:
                _read(f, pq.read_metadata)

    def abort(self) -> None:
        """The sweep failed before its first chunk: leave the directory as it was found."""
        if self.dir is not None:
            self.dir.abort()

    def close(self) -> None:
        """Release the directory's lock."""
        if self.dir is not None:
            self.dir.close()

    def _part_files(self, prefix: str) -> dict[str, Path]:
        """Part files ``prefix-TAG.parquet`` by TAG (names that do not match exactly are not parts)."""
        parts = self.parts
        if not parts.is_dir():
            return {}
        out = {}
        for f in parts.iterdir():
            m = _PART.match(f.name)
            if m and m.group(1) == prefix:
                out[m.group(2)] = f
        return dict(sorted(out.items()))

    def _owners(self) -> tuple[dict[int, str], dict[str, pa.Table]]:
        """Which runs part owns each run (the first by name), and the runs parts' tables."""
        import pyarrow.parquet as pq

        owners: dict[int, str] = {}
        tables: dict[str, pa.Table] = {}
        first_rows: dict[int, Row] = {}
        for tag, f in self._part_files("runs").items():
            t = _read(f, pq.read_table)
            tables[tag] = t
            for row in t.to_pylist():
                r = int(row["run"])
                if r not in owners:
                    owners[r], first_rows[r] = tag, row
                elif not all(_same(row.get(k), first_rows[r].get(k)) for k in set(row) | set(first_rows[r])):
                    raise SweepDirError(
                        f"run {r} is in two parts with different results ({self.parts / f'runs-{owners[r]}.parquet'} "
                        f"and {f}); delete the one that does not belong"
                    )
        return owners, tables

    def done_runs(self) -> set[int]:
        """Runs whose chunk finished; orphan trials parts (their chunk died) are removed."""
        self.parts.mkdir(parents=True, exist_ok=True)
        runs = self._part_files("runs")
        for tag, f in self._part_files("trials").items():
            if tag not in runs:
                f.unlink()
        owners, _ = self._owners()
        return set(owners)

    def write_chunk(self, runs: list[Row], trials: list[Row]) -> None:
        """Store one finished chunk: trials part first, then the runs part that commits it."""
        if not runs:
            return
        tag = f"{min(r['run'] for r in runs):06d}.parquet"
        self.parts.mkdir(parents=True, exist_ok=True)
        if trials:
            write_table(self.parts / f"trials-{tag}", trials)
        write_table(self.parts / f"runs-{tag}", runs)
        if self.dir is not None:
            self.dir.commit()

    def _gather(self) -> tuple[pa.Table | None, pa.Table | None]:
        import pyarrow as pa
        import pyarrow.compute as pc
        import pyarrow.parquet as pq

        owners, run_tables = self._owners()
        run_parts = []
        for tag, t in run_tables.items():
            mine = [r for r, o in owners.items() if o == tag]
            run_parts.append(t.filter(pc.is_in(t.column("run"), pa.array(mine, type=t.column("run").type))))
        trial_parts = []
        for tag, f in self._part_files("trials").items():
            if tag not in run_tables:
                continue
            t = _read(f, pq.read_table)
            mine = [r for r, o in owners.items() if o == tag]
            trial_parts.append(t.filter(pc.is_in(t.column("run"), pa.array(mine, type=t.column("run").type))))
        runs = (
            pa.concat_tables(run_parts, promote_options="default").sort_by([("run", "ascending")])
            if run_parts
            else None
        )
        trials = (
            pa.concat_tables(trial_parts, promote_options="default").sort_by([("run", "ascending"), ("k", "ascending")])
            if trial_parts
            else None
        )
        return runs, trials

    def finalize(self) -> tuple[pa.Table | None, pa.Table | None]:
        """Rebuild ``runs.parquet`` and ``trials.parquet`` from the parts; returns both tables."""
        import pyarrow.parquet as pq

        runs, trials = self._gather()
        for name, table in (("runs.parquet", runs), ("trials.parquet", trials)):
            if table is not None:
                with atomic_path(self.out / name) as tmp:
                    pq.write_table(table, tmp)
        return runs, trials


def read_tables(out: str | Path) -> tuple[pa.Table, pa.Table]:
    """``runs.parquet`` and ``trials.parquet`` of a finished sweep directory."""
    import pyarrow.parquet as pq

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
