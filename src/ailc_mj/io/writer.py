"""The observer that keeps a run directory up to date, trial by trial (layout: :mod:`ailc_mj.io.runfiles`)."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ..loop import RunInfo, Solution, TrialRecord
from ..model.reference import output_times
from .atomic import write_json, write_npz, write_npz_lazy
from .export import export_model
from .identity import RunIdentity
from .outputdir import OutputDir
from .runfiles import MARKER, SUMMARY, TRIALS, trial_path
from .trialfile import record_arrays


class RunWriter:
    """Observer that keeps a run directory up to date, trial by trial.

    Args:
      out: the open output directory (:class:`ailc_mj.rundir.OutputDir`): the start files
        go into it at ``on_start`` (staged and shown together), each trial at ``on_trial``
        (the first one commits a replacement), the gathered arrays at ``on_finish``.
      identity: the run's :class:`RunIdentity`.
      history: the records of the trials already on disk (a resumed run).

    ``trials.npz`` is stacked from the trial files, one array at a time (not from the
    solution's records, which may hold only the last trial's arrays: ``keep="last"``).
    """

    def __init__(self, out: OutputDir, identity: RunIdentity, *, history: Sequence[TrialRecord] = ()) -> None:
        self.dir = out
        self.identity = identity
        self.run_id = identity.run_id
        self.names: tuple[str, ...] | None = None
        self.history = tuple(history)
        self.rows: list[dict[str, Any]] = [r.metrics() for r in history]
        self.header: dict[str, Any] = {}
        self.trials_written = len(history)

    def on_start(self, info: RunInfo) -> None:
        p = info.problem
        truth = info.true_params
        self.names = p.param_names
        self.rows = [r.metrics(self.names) for r in self.history]
        self.header = {
            "format": MARKER,
            "run_id": self.run_id,
            "config": self.identity.config,
            "true_params": None if truth is None else {n: float(v) for n, v in zip(self.names, truth, strict=True)},
            "dt": p.dt,
            "samples": p.samples,
            "law": info.law.name,
        }
        self.dir.clean()
        target = self.dir.target
        if self.dir.mode != "resume" or not (target / "reference.npz").is_file():
            write_npz(target / "reference.npz", t=output_times(p.dt, p.samples), r=p.reference)
        if self.dir.mode == "resume":
            return
        (target / TRIALS).mkdir(exist_ok=True)
        self.identity.write(target)
        self._summary("running", "")
        self.dir.start()

    def _summary(self, status: str, message: str, **extra: Any) -> None:
        write_json(
            self.dir.target / SUMMARY,
            {**self.header, "status": status, "message": message, **extra, "iterations": self.rows},
        )

    def on_trial(self, rec: TrialRecord) -> None:
        target = self.dir.target
        (target / TRIALS).mkdir(exist_ok=True)
        write_npz(trial_path(target, rec.k), **record_arrays(rec, self.run_id))
        self.rows = [r for r in self.rows if r["k"] < rec.k] + [rec.metrics(self.names)]
        self._summary("running", "")
        self.trials_written = rec.k + 1
        self.dir.commit()

    def on_finish(self, sol: Solution) -> None:
        p = sol.info.problem
        target = self.dir.target
        files = [trial_path(target, r.k) for r in sol.records]
        arrays: dict[str, Callable[[], Any]] = {
            "t": lambda: output_times(p.dt, p.samples),
            "R": lambda: p.reference,
            "best_input": lambda: sol.best_input,
        }
        for name in ("u", "y", "e", "position", "velocity"):
            arrays[name.upper() if name in "uye" else name] = _stacker(files, name)
        write_npz_lazy(target / "trials.npz", arrays)
        export_model(target, sol)
        self.rows = [r.metrics(self.names) for r in sol.records]
        self._summary(sol.status.value, sol.message, best_k=sol.best_k)


def _stacker(files: Sequence[Path], name: str) -> Callable[[], np.ndarray]:
    """The (trials x N ...) stack of the array ``name`` of the trial files ``files``, read one
    file at a time (what ``np.stack`` of the records' arrays gives, bit for bit)."""

    def stack() -> np.ndarray:
        out: np.ndarray | None = None
        for i, f in enumerate(files):
            with np.load(f, allow_pickle=False) as z:
                a = z[name]
            if out is None:
                out = np.empty((len(files), *a.shape), dtype=a.dtype)
            out[i] = a
        assert out is not None  # a finished run has a trial
        return out

    return stack


__all__ = ["RunWriter"]
