"""Files: ONE atomic write, the output-directory rule and lock, run directories written and read back.

- :mod:`~ailc_mj.io.atomic`: the atomic write (and JSON, npz through it);
- :mod:`~ailc_mj.io.rundir` (the rule, the lock) and :mod:`~ailc_mj.io.outputdir` (an output
  directory opened under it), for runs, sweeps and reproductions alike;
- a run directory: :mod:`~ailc_mj.io.runfiles` (its layout), :mod:`~ailc_mj.io.identity`
  (the run id), :mod:`~ailc_mj.io.trialfile` (a trial's file), :mod:`~ailc_mj.io.writer`
  (written trial by trial), :mod:`~ailc_mj.io.observers` (with its recording),
  :mod:`~ailc_mj.io.resume` (read back for resuming), :mod:`~ailc_mj.io.rundata` (read back
  as data), :mod:`~ailc_mj.io.export` (the identified model: ``model.npz``, ``model.json``,
  ``to_control``);
- :mod:`~ailc_mj.io.provenance`: the command, version and commit a result file names.
"""

from typing import TYPE_CHECKING

from .._lazy import lazy

if TYPE_CHECKING:
    from .atomic import atomic_path as atomic_path
    from .atomic import atomic_write as atomic_write
    from .atomic import atomic_write_text as atomic_write_text
    from .atomic import write_json as write_json
    from .atomic import write_npz as write_npz
    from .export import export_model as export_model
    from .export import to_control as to_control
    from .identity import RunIdentity as RunIdentity
    from .identity import run_identity as run_identity
    from .observers import directory_observers as directory_observers
    from .outputdir import OutputDir as OutputDir
    from .resume import Resumable as Resumable
    from .resume import load_resumable as load_resumable
    from .rundata import RunData as RunData
    from .rundata import from_solution as from_solution
    from .rundata import load_run as load_run
    from .rundir import OutputDirError as OutputDirError
    from .rundir import kind_of as kind_of
    from .runfiles import RunDirError as RunDirError
    from .writer import RunWriter as RunWriter

# Loaded on first use (PEP 562), not with the package: a sweep's main process needs the atomic
# write and the output directory before its workers start, not the run machinery that
# export, observers and rundata import (loop, control, scipy: ~0.7 s).
_WHERE = {
    "atomic_path": "atomic",
    "atomic_write": "atomic",
    "atomic_write_text": "atomic",
    "write_json": "atomic",
    "write_npz": "atomic",
    "export_model": "export",
    "to_control": "export",
    "RunIdentity": "identity",
    "run_identity": "identity",
    "directory_observers": "observers",
    "OutputDir": "outputdir",
    "Resumable": "resume",
    "load_resumable": "resume",
    "RunData": "rundata",
    "from_solution": "rundata",
    "load_run": "rundata",
    "OutputDirError": "rundir",
    "kind_of": "rundir",
    "RunDirError": "runfiles",
    "RunWriter": "writer",
}


__getattr__, __dir__ = lazy(__name__, _WHERE, globals())

__all__ = [
    "OutputDir",
    "OutputDirError",
    "Resumable",
    "RunData",
    "RunDirError",
    "RunIdentity",
    "RunWriter",
    "atomic_path",
    "atomic_write",
    "atomic_write_text",
    "directory_observers",
    "export_model",
    "from_solution",
    "kind_of",
    "load_resumable",
    "load_run",
    "run_identity",
    "to_control",
    "write_json",
    "write_npz",
]
