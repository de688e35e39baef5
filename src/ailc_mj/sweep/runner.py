"""Running a sweep: runs chunked into tasks, tasks handed to an executor, rows streamed to disk.

- A task (:class:`~ailc_mj.sweep.task.Task`) is a chunk of runs with their resolved configs
  (the spec is expanded and applied once, here) and, on Dask, the files they read (the MJCF
  text, ``U_0``): a Dask worker needs only the package (:mod:`ailc_mj.sweep.task`). Inside a task the
  runs that share a MuJoCo model structure advance in lock step, their trials run as one
  batched rollout (:func:`ailc_mj.loop.run_many`); other plants run one after the other.
- The executor schedules the tasks; this module never does. The default is a local
  process pool over every core (``concurrent.futures.ProcessPoolExecutor``); a Dask
  distributed client (``Client(address).get_executor()``, or a ``LocalCluster``) takes
  the same tasks unchanged. On the local pool a bounded window of tasks is in flight (the
  rest are built while the workers run); Dask gets every task at once. Finished chunks are
  stored as they come (:mod:`ailc_mj.sweep.store`), batched into one part per
  :data:`FLUSH_SECONDS` when the chunk size is the default.
- Results do not depend on the executor, the chunking or the order of completion: every
  run is seeded by its spec (:mod:`ailc_mj.sweep.spec`), and the tables are sorted by run.
  Wall times are therefore kept out of the tables (``summary.md`` reports them).

Workers and their lifetime: :mod:`ailc_mj.sweep.executors`.
"""

from __future__ import annotations

import concurrent.futures
import math
import os
import threading
import time
import warnings
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass
from typing import Any

from .._warning import MujocoCompileWarning
from .executors import SweepWorkerError, dask_executor, local_pool
from .spec import RunSpec, SweepSpec, from_dict
from .store import Row, SweepStore
from .task import FileShipper, Task, run_task

FLUSH_SECONDS = 1.0  # default-sized chunks are stored together at most this often


def run_chunk(spec_data: dict[str, Any], run_ids: Sequence[int]) -> tuple[list[Row], list[Row]]:
    """The runs ``run_ids`` of the sweep ``spec_data`` (plain data), as one task; (run rows, trial rows)."""
    spec = from_dict(spec_data)
    every = spec.expand()
    runs = [every[i] for i in run_ids]
    run_rows, trial_rows, _ = run_task(FileShipper().task(runs, [spec.config(r) for r in runs]))
    return run_rows, trial_rows


def tasks_of(spec: SweepSpec, groups: Sequence[Sequence[RunSpec]], *, ship: bool = True) -> Iterator[Task]:
    """The tasks of ``groups`` of runs, built one at a time (configs resolved; with ``ship``,
    the files they read go with them, each read once: :class:`~ailc_mj.sweep.task.FileShipper`)."""
    shipper = FileShipper(ship=ship)
    for g in groups:
        yield shipper.task(g, [spec.config(r) for r in g])


def chunks(run_ids: Sequence[int], size: int) -> list[list[int]]:
    """Consecutive chunks of ``size`` runs (the last may be shorter)."""
    return [list(run_ids[i : i + size]) for i in range(0, len(run_ids), size)]


def default_chunk_size(runs: int, workers: int) -> int:
    """About 32 tasks per worker (a short tail: the last tasks finish together), at most 16
    runs each; a task costs ~1 ms beside its runs (~50 ms each at N = 1000), and the batched
    rollout gains nothing measurable from larger chunks."""
    return max(1, min(16, math.ceil(runs / (32 * max(workers, 1)))))


@dataclass(frozen=True)
class SweepReport:
    """What :func:`run_sweep` did (``workers`` is None on an existing Dask cluster: its own)."""

    runs: int
    skipped: int
    seconds: float
    workers: int | None
    executor: str

    @property
    def runs_per_second(self) -> float:
        return self.runs / self.seconds if self.seconds > 0 else math.nan


def check_pool(workers: int | None, chunk_size: int | None) -> int:
    """The number of workers (default: every core); ValueError for a bad ``workers`` or ``chunk_size``."""
    workers = workers if workers is not None else (os.cpu_count() or 1)
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise ValueError(f"workers must be an integer >= 1, got {workers!r}")
    if chunk_size is not None and (isinstance(chunk_size, bool) or not isinstance(chunk_size, int) or chunk_size < 1):
        raise ValueError(f"chunk_size must be an integer >= 1, got {chunk_size!r}")
    return workers


def run_sweep(
    spec: SweepSpec,
    out: str | os.PathLike[str] | SweepStore,
    *,
    workers: int | None = None,
    dask: str | None = None,
    resume: bool = False,
    force: bool = False,
    chunk_size: int | None = None,
    progress: bool = False,
    on_chunk: Callable[[int, int], None] | None = None,
) -> SweepReport:
    """Run every run of ``spec`` not yet in ``out``, storing each chunk as it finishes.

    Args:
      spec: the sweep.
      out: the sweep directory (:mod:`ailc_mj.sweep_store`), opened here under the
        directory rule and locked for the call; or a :class:`SweepStore` already prepared
        for ``spec`` (then ``resume`` and ``force`` are not used and the store stays open).
      workers: processes (default: every core); with ``dask="local"`` the LocalCluster's.
      dask: None (local process pool), ``"local"`` or a scheduler address ``tcp://HOST:PORT``.
      resume: continue the sweep in ``out``, skipping finished runs.
      force: overwrite a non-empty ``out`` that is not resumed.
      chunk_size: runs per task (default :func:`default_chunk_size`).
      progress: show a progress bar (tqdm, on stderr); the command line asks for it on a terminal.
      on_chunk: called with (runs done, runs total) after each stored chunk.
    """
    workers = check_pool(workers, chunk_size)
    if isinstance(out, SweepStore):
        if out.dir is None:
            raise ValueError("run_sweep needs a prepared SweepStore (SweepStore.prepare) or a directory")
        return _run(spec, out, out.done_runs(), workers, dask, chunk_size, progress, on_chunk)
    store = SweepStore(out)
    done = store.prepare(spec.to_dict(), resume=resume, force=force)
    try:
        return _run(spec, store, done, workers, dask, chunk_size, progress, on_chunk)
    except BaseException:
        store.abort()
        raise
    finally:
        store.close()


def _preload_finish() -> None:
    """Import what storing the chunks needs (pyarrow) and what the finish needs (the recording:
    rerun) while the workers start and run."""
    try:
        import pyarrow.parquet  # noqa: F401

        from ..recording import record_sweep  # noqa: F401
        from . import finish, summary  # noqa: F401
    except Exception:  # pragma: no cover - the finish reports it where it is needed
        pass


def _drain(
    pool: concurrent.futures.Executor,
    tasks: Iterator[Task],
    window: int,
    buf_runs: list[Row],
    buf_trials: list[Row],
    flush: Callable[[], None],
    last_flush: Callable[[], float],
    flush_after: float,
) -> None:
    """Keep up to ``window`` tasks in flight, collect their rows, ``flush`` them when due."""
    pending: set[concurrent.futures.Future[Any]] = set()
    warned: set[str] = set()
    for task in tasks:
        pending.add(pool.submit(run_task, task))
        if len(pending) >= window:
            break
    while pending:
        ready, pending = concurrent.futures.wait(pending, return_when=concurrent.futures.FIRST_COMPLETED)
        for fut in ready:
            run_rows, trial_rows, notices = fut.result()
            buf_runs.extend(run_rows)
            buf_trials.extend(trial_rows)
            for text in notices:
                if text not in warned:  # once per sweep, however many workers met it
                    warned.add(text)
                    warnings.warn(text, MujocoCompileWarning, stacklevel=2)
        for task in tasks:  # refill the window
            pending.add(pool.submit(run_task, task))
            if len(pending) >= window:
                break
        if not pending or time.monotonic() - last_flush() >= flush_after:
            flush()


def _flush_quietly(flush: Callable[[], None]) -> None:
    """Store the finished runs still buffered while another error is on its way out."""
    try:
        flush()
    except Exception:  # the error being raised is the one to report
        pass


def _run(
    spec: SweepSpec,
    store: SweepStore,
    done: set[int],
    workers: int,
    dask: str | None,
    chunk_size: int | None,
    progress: bool,
    on_chunk: Callable[[int, int], None] | None,
) -> SweepReport:
    every = spec.expand()
    todo = [r for r in every if r.run not in done]
    per_point = [0] * spec.points  # finished runs of each point, for "points done"
    for r in every:
        per_point[r.point] += r.run in done
    size = chunk_size or default_chunk_size(len(todo), workers)
    flush_after = 0.0 if chunk_size else FLUSH_SECONDS  # a chunk size asked for: each chunk stored
    # Dask workers may be other machines: the files go with the tasks. The local pool's
    # workers read this machine's files (resolved here, so messages name them as given).
    tasks = tasks_of(spec, [todo[i : i + size] for i in range(0, len(todo), size)], ship=dask is not None)
    # Tasks in flight. The local pool: every worker busy and the next ones queued, while the
    # rest are built. Dask: all of them (its scheduler queues them and sees every worker of
    # the cluster, however many; this process's ``workers`` says nothing about them).
    window = 2 * workers + 2 if dask is None else max(1, len(todo))
    t0 = time.perf_counter()
    executor = local_pool(workers) if dask is None else dask_executor(dask, workers)
    finished = len(done)
    total = spec.runs
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=total, initial=finished, unit="run", desc=spec.name, dynamic_ncols=True)
    buf_runs: list[Row] = []
    buf_trials: list[Row] = []
    last_flush = time.monotonic()

    def flush() -> None:
        nonlocal finished, last_flush
        if not buf_runs:
            return
        store.write_chunk(buf_runs, buf_trials)
        finished += len(buf_runs)
        for row in buf_runs:
            per_point[row["point"]] += 1
        if bar is not None:
            full = sum(c == spec.repetitions for c in per_point)
            bar.set_postfix_str(f"points {full}/{spec.points}", refresh=False)
            bar.update(len(buf_runs))
        buf_runs.clear()
        buf_trials.clear()
        last_flush = time.monotonic()
        if on_chunk is not None:
            on_chunk(finished, total)

    try:
        if todo:
            threading.Thread(target=_preload_finish, daemon=True, name="preload-finish").start()
            with executor as pool:
                try:
                    _drain(pool, tasks, window, buf_runs, buf_trials, flush, lambda: last_flush, flush_after)
                except BrokenProcessPool:
                    _flush_quietly(flush)
                    raise SweepWorkerError(
                        f"a worker process died (killed, or out of memory) before its runs finished; "
                        f"{finished} of {total} runs are stored in {str(store.out)!r}: continue with --resume"
                    ) from None
                except BaseException:
                    _flush_quietly(flush)  # the runs that did finish are kept (an interrupt, a failed run)
                    raise
            flush()
    finally:
        if bar is not None:
            bar.close()
    seconds = time.perf_counter() - t0
    return SweepReport(
        runs=len(todo),
        skipped=len(done),
        seconds=seconds,
        workers=None if dask not in (None, "local") else workers,
        executor=dask or "local-pool",
    )


__all__ = [
    "FLUSH_SECONDS",
    "SweepReport",
    "check_pool",
    "chunks",
    "default_chunk_size",
    "run_chunk",
    "run_sweep",
    "tasks_of",
]
