"""A sweep's task: its runs' resolved configs and the files they read, shipped together.

A task carries everything a worker needs besides the package: each run's identifying
:class:`~ailc_mj.sweep.spec.RunSpec`, its resolved :class:`~ailc_mj.config.ExperimentConfig`
(the spec expanded and applied in the main process, once), and the contents of the files
those configs name -- the MJCF model (``plant.model``) and ``U_0`` (``controller.initial_input``)
-- keyed by their SHA-256. A worker on another machine therefore needs neither the spec nor
the model files at the same paths: :func:`run_task` writes each file it was sent once per
worker process into a private cache directory (named by its hash, under the system temporary
directory) and points the configs there. An MJCF that itself refers to other files (meshes,
``<include file=...>``) is shipped by path instead: those files must then be at the same
path on every worker. Files are shipped on Dask only; the local pool's workers share this
machine's files and get the paths as resolved in the main process.

This module imports nothing heavy at import time (the main process builds tasks without
numpy, scipy or mujoco); :func:`run_task` imports the run machinery in the worker.
"""

from __future__ import annotations

import dataclasses
import hashlib
import os
import tempfile
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

from ..config import ConfigError, ExperimentConfig, initial_input_path, resolve_model_path
from ..config.paths import mjcf_names_other_files

if TYPE_CHECKING:
    from .spec import Row, RunSpec


@dataclass(frozen=True)
class ShippedFile:
    """A file's name (kept for messages) and contents."""

    name: str
    data: bytes


@dataclass(frozen=True)
class Task:
    """Runs of one sweep to run together (see the module docstring).

    Attributes:
      runs: the runs' indices and overrides (their rows' identifying columns).
      configs: each run's resolved config, in the same order.
      files: SHA-256 hex -> contents, for every file a config names by ``file:<sha>``.
    """

    runs: tuple[RunSpec, ...]
    configs: tuple[ExperimentConfig, ...]
    files: dict[str, ShippedFile] = field(default_factory=dict)


class FileShipper:
    """Reads each file a config names once, and rewrites the config to name its hash.

    A path that does not resolve to a readable file is sent as this process resolved it
    (absolute): the worker then reports it as ``ailc-mj run`` here would (a missing model,
    a directory, ...). With ``ship=False`` (the local pool: the workers share this machine's
    files) every model path is sent that way, so messages name the user's file.
    """

    def __init__(self, *, ship: bool = True) -> None:
        self.ship = ship
        self._by_path: dict[Path, tuple[str, ShippedFile] | None] = {}

    def _ship(self, path: Path | None, *, mjcf: bool) -> tuple[str, ShippedFile] | None:
        if path is None or not self.ship:
            return None
        key = path.absolute()
        if key not in self._by_path:
            shipped = None
            if path.is_file():
                data = path.read_bytes()
                if not (mjcf and mjcf_names_other_files(data)):  # its assets would not follow it
                    shipped = (hashlib.sha256(data).hexdigest(), ShippedFile(path.name, data))
            self._by_path[key] = shipped
        return self._by_path[key]

    def task(self, runs: Sequence[RunSpec], configs: Sequence[ExperimentConfig]) -> Task:
        """The task of ``runs`` (configs resolved), carrying the files they read."""
        files: dict[str, ShippedFile] = {}
        out = []
        for c in configs:
            plant, ctrl = c.plant, c.controller
            if plant.kind == "mujoco":
                path = resolve_model_path(c)
                got = self._ship(path, mjcf=True)
                if got is not None:
                    files[got[0]] = got[1]
                    plant = dataclasses.replace(plant, model=f"file:{got[0]}")
                elif str(path) != plant.model:  # as this process resolved it, not the worker's directory
                    plant = dataclasses.replace(plant, model=str(path))
            got = self._ship(initial_input_path(c), mjcf=False)
            if got is not None:
                files[got[0]] = got[1]
                ctrl = dataclasses.replace(ctrl, initial_input=f"file:{got[0]}")
            same = plant is c.plant and ctrl is c.controller
            out.append(c if same else dataclasses.replace(c, plant=plant, controller=ctrl))
        return Task(runs=tuple(runs), configs=tuple(out), files=files)


_CACHE: dict[str, str] = {}  # sha -> path, this worker process's files already written


def _cache_dir() -> Path:
    uid = os.getuid() if hasattr(os, "getuid") else "user"
    return Path(tempfile.gettempdir()) / f"ailc_mj-{uid}-files"


def materialize(sha: str, shipped: ShippedFile) -> str:
    """The path of ``shipped`` in this worker's cache, written (atomically) on first use."""
    path = _CACHE.get(sha)
    if path is not None and Path(path).is_file():
        return path
    if hashlib.sha256(shipped.data).hexdigest() != sha:
        raise ConfigError(f"the shipped file {shipped.name!r} does not match its hash {sha[:12]}: damaged in transit")
    folder = _cache_dir() / sha
    folder.mkdir(parents=True, exist_ok=True)
    target = folder / shipped.name
    if not (target.is_file() and target.read_bytes() == shipped.data):
        tmp = folder / f".{shipped.name}.{os.getpid()}.tmp"
        tmp.write_bytes(shipped.data)
        os.replace(tmp, target)  # two workers of one machine may write it at once: both whole
    _CACHE[sha] = str(target)
    return str(target)


def localize(config: ExperimentConfig, files: dict[str, ShippedFile]) -> ExperimentConfig:
    """``config`` with every ``file:<sha>`` it names replaced by the cached file's path."""
    plant, ctrl = config.plant, config.controller
    if plant.model.startswith("file:"):
        sha = plant.model[5:]
        plant = dataclasses.replace(plant, model=materialize(sha, files[sha]))
    if ctrl.initial_input is not None and ctrl.initial_input.startswith("file:"):
        sha = ctrl.initial_input[5:]
        ctrl = dataclasses.replace(ctrl, initial_input=materialize(sha, files[sha]))
    if plant is config.plant and ctrl is config.controller:
        return config
    return dataclasses.replace(config, plant=plant, controller=ctrl)


def run_task(task: Task) -> tuple[list[Row], list[Row], list[str]]:
    """The worker's side: run the task's runs; returns (run rows, trial rows, warnings). Plain data.

    Runs that share a MuJoCo model structure advance in lock step, their trials batched into
    one rollout (:func:`ailc_mj.loop.run_many`). The warnings are MuJoCo's compiler's on the
    task's MJCF files (:class:`~ailc_mj.plant.MujocoCompileWarning`), each once: the worker
    does not print them, the sweep's main process issues them (one line each, not one per
    worker; a worker on another machine has no terminal the user sees).
    """
    import warnings

    from .._warning import MujocoCompileWarning
    from ..experiment import build
    from ..loop import run_many
    from .metrics import TIMING, param_columns, run_metrics

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", MujocoCompileWarning)
        exps = [build(localize(c, task.files)) for c in task.configs]
    notices = list(dict.fromkeys(w for e in exps for w in getattr(e.plant, "compile_warnings", ())))
    for sha, f in task.files.items():  # a shipped file by the name it was sent with, not this cache's path
        if sha in _CACHE:
            notices = [n.replace(repr(_CACHE[sha]), repr(f.name)) for n in notices]
    sols = run_many([e.stepper() for e in exps], [e.plant for e in exps])
    run_rows: list[Row] = []
    trial_rows: list[Row] = []
    for r, e, sol in zip(task.runs, exps, sols, strict=True):
        run_rows.append(run_metrics(r, e, sol))
        names = e.problem.param_names
        keyed = names if tuple(names) != ("zeta", "omega_n") else None  # None: the slider's flat columns
        drop = (*TIMING, "params", "std_errors")  # Parquet gets the flat NAME_hat, NAME_se instead
        for rec in sol.records:
            m = {k: v for k, v in rec.metrics(keyed).items() if k not in drop}
            trial_rows.append({"run": r.run, **m, **param_columns(names, rec.estimate, rec.std_errors)})
    return run_rows, trial_rows, notices


__all__ = ["FileShipper", "ShippedFile", "Task", "localize", "materialize", "run_task"]
