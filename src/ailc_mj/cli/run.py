"""``ailc-mj run``: a new run, or one continued (``--resume``) from its own files, under the
directory rule (:mod:`ailc_mj.io.rundir`). The numerical stack is imported only once the
config is known good (the command line answers bad input before numpy loads)."""

from __future__ import annotations

import argparse
import signal
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ..config import ExperimentConfig, load_toml, preset_config, with_overrides
from . import signals
from .errors import EXIT_PLANT_FAILED, CommandError, UsageError, exit_code
from .observers import TablePrinter

if TYPE_CHECKING:
    from ..loop import Status


_FLAGS = (
    ("lam", "controller.lam"),
    ("iterations", "trial.iterations"),
    ("mode", "controller.mode"),
    ("zeta0", "controller.zeta0"),
    ("omega_n0", "controller.omega_n0"),
    ("noise_std", "plant.noise_std"),
    ("seed", "trial.seed"),
    ("input", "controller.initial_input"),
)


def _config_from_args(args: argparse.Namespace) -> ExperimentConfig:
    if (args.preset is None) == (args.config is None):
        raise UsageError("give exactly one of --preset NAME or --config FILE")
    config = preset_config(args.preset) if args.preset else load_toml(args.config)
    overrides: dict[str, Any] = {}
    for flag, key in _FLAGS:
        value = getattr(args, flag)
        if value is not None:
            overrides[key] = str(Path(value).resolve()) if flag == "input" else value
    return with_overrides(config, overrides) if overrides else config


def _given_config_flags(args: argparse.Namespace) -> list[str]:
    given = [f"--{f.replace('_', '-')}" for f, _ in _FLAGS if getattr(args, f) is not None]
    return given + [f for f, v in (("--preset", args.preset), ("--config", args.config)) if v]


def run_observers(args: argparse.Namespace, exp: Any, writer: Any, history: Sequence[Any]) -> list[Any]:
    """The run's observers: its directory's (files, the recording unless --no-record), the table."""
    from ..io import directory_observers

    observers = directory_observers(writer, exp, record=not args.no_record, name=exp.config.name, history=history)
    return observers if args.quiet else [*observers, TablePrinter()]


def _wrote(out: Path, args: argparse.Namespace) -> None:
    print(
        f"wrote {out}/summary.json and {out}/trials.npz"
        + ("" if args.no_record else f"; recording {out}/recording.rrd")
    )


def _execute(args: argparse.Namespace, od: Any, exp: Any, identity: Any, history: Sequence[Any]) -> int:
    """Run ``exp`` into the open directory ``od``; the exit code of its status."""
    from ..io import RunWriter
    from ..plant import PlantError

    out = od.path
    writer = RunWriter(od, identity, history=history)
    observers = run_observers(args, exp, writer, history)
    try:
        # each trial is on disk (the writer) before the next starts: keep only the last in memory
        sol = exp.run(observers, history=history, keep="last")
    except KeyboardInterrupt as exc:
        committed = od.committed
        od.abort()
        n = writer.trials_written
        if committed and n:
            what = f"after trial {n - 1}; continue with: ailc-mj run --resume {out}"
        elif od.mode == "resume":
            what = f"before trial {n} finished; continue with: ailc-mj run --resume {out}"
        else:
            what = f"before trial 0 finished; {out} left as it was"
        raise signals.Interrupted(getattr(exc, "signum", signal.SIGINT), f"interrupted {what}") from None
    except PlantError as exc:  # trial 0 could not run: nothing to keep
        left = "" if od.committed else f"; {out} left as it was"
        od.abort()
        raise CommandError(f"plant_failed: {exc}{left}", EXIT_PLANT_FAILED) from None
    except BaseException:
        od.abort()
        raise
    _wrote(out, args)
    return exit_code(sol.status)


def _resumable(identity: Any) -> Any:
    """The run directory's ``validate``: in "resume" mode, every file read and checked.

    Reads only, so that it runs before the lock is taken and a refusal leaves the
    directory untouched (mtimes included). ``identity``: the run of the config given on
    the command line, which must be the stored one; None when the config comes from the
    directory (``--resume DIR`` alone).
    """

    def validate(path: Path, mode: str) -> Any:
        if mode != "resume":
            return None
        from ..io.identity import check_identity
        from ..io.resume import load_resumable

        run = load_resumable(path)
        if identity is not None:
            check_identity(run.stored, identity, given=True)
        run.finished  # noqa: B018 - reads the final status: an unknown one is refused here, before the lock
        return run

    return validate


def _open_run(args: argparse.Namespace, out: Path, exp: Any, identity: Any, *, require_existing: bool) -> int:
    """Run ``exp`` into ``out``, or continue or replace the run there, under the directory rule.

    ``exp``, ``identity``: the run of the config given (None for ``--resume DIR`` alone,
    which continues the stored run). Returns the exit code.

    Everything that can refuse is checked first, without the lock (see
    :meth:`ailc_mj.rundir.OutputDir.check`); a finished run with nothing a killed writer
    left (temporary files, a lock file) is reported without taking the lock at all, so
    that ``--resume`` of a finished run changes nothing, not even the directory's mtime.
    """
    from ..io.outputdir import OutputDir
    from ..io.rundir import leftovers
    from ..io.runfiles import TRIALS, run_state

    kw: dict[str, Any] = {
        "kind": "run",
        "resume": args.resume is not None,
        "force": args.force,
        "state": run_state,
        "require_existing": require_existing,
        "validate": _resumable(identity),
    }
    checked = OutputDir.check(out, **kw)
    run = checked.value
    if run is not None and run.finished is not None and not leftovers(out, subdirs=(TRIALS,)):
        return _finished(out, run.finished)
    with OutputDir.open(out, command="ailc-mj run", subdirs=(TRIALS,), checked=checked, **kw) as od:
        if od.mode == "resume":
            return _continue(args, od, od.value)
        return _execute(args, od, exp, identity, ())


def _finished(out: Path, status: Status) -> int:
    print(f"{out} already finished ({status.value}); nothing to resume")
    return exit_code(status)


def _continue(args: argparse.Namespace, od: Any, run: Any) -> int:
    """Continue the checked run ``run`` (:func:`ailc_mj.storage.load_resumable`) in ``od``."""
    from ..io.runfiles import CONFIG, RunDirError

    out = od.path
    status = run.finished
    if status is not None:
        od.clean()  # what a kill after the last file left: temporary files, the lock file
        return _finished(out, status)
    history = run.history
    if not args.quiet:
        print(f"resuming {out} after trial {len(history) - 1}" if history else f"restarting {out}: no trial finished")
    try:
        return _execute(args, od, run.experiment, run.identity, history)
    except ValueError as exc:  # the history does not end where the stopping rules say
        if str(exc).startswith("cannot resume"):
            raise RunDirError(f"{out}: {exc} ({CONFIG} and the trial files disagree)") from None
        raise


def cmd_run(args: argparse.Namespace) -> int:
    """``run``: a new run; with ``--resume`` the run continued (from its own files alone).

    ``--resume DIR`` alone continues the run in DIR with the config stored there. With a
    config (``--preset``/``--config`` and flags) ``--resume`` continues the run in the
    output directory if it is this config's run (refused if not), and starts it if the
    directory is new or empty.
    """
    resume = args.resume is not None
    if resume and args.force:
        raise UsageError("give at most one of --resume and --force")
    flags = _given_config_flags(args)
    if resume and not flags:
        where = args.resume or args.out
        if not where:
            raise UsageError("--resume needs the run's directory: --resume DIR, or a config and --out DIR --resume")
        return _open_run(args, Path(where), None, None, require_existing=True)
    if resume and args.preset is None and args.config is None:
        raise UsageError(f"--resume takes the config from the run; drop {', '.join(flags)}")
    if resume and args.resume and args.out and Path(args.resume) != Path(args.out):
        raise UsageError("give the run's directory once: --resume DIR, or --out DIR --resume")
    config = _config_from_args(args)
    out = Path(args.resume or args.out or Path("runs") / config.name)
    from ..experiment import build  # after the config is known good (see the imports above)
    from ..io import run_identity

    exp = build(config)
    identity = run_identity(exp.config, exp.initial_input)
    return _open_run(args, out, exp, identity, require_existing=False)


__all__ = ["cmd_run", "run_observers"]
