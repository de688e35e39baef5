"""The command line: ``ailc-mj run | sweep | presets | plot | reproduce``.

Errors in the user's input print one line, ``ailc-mj: error: ...``, and exit with code 2.
Exit codes (:func:`~ailc_mj.cli.errors.exit_code`, also in ``ailc-mj --help``): 0 a run converged or ran all
its updates (a sweep or reproduction: every run ran, whatever their statuses); 1 a sweep's
worker process died (resumable); 2 usage or input error; 3 the run diverged; 4 the plant
failed (MuJoCo unstable); 130 interrupted by SIGINT (Ctrl-C), 143 by SIGTERM.

Output directories follow one rule (:mod:`ailc_mj.io.rundir`): a new directory is created,
an existing one of the same kind is continued only with ``--resume`` and replaced only
with ``--force``, anything else is refused; a lock keeps a second writer out.
``ailc-mj run --resume DIR`` (or the same command line plus ``--resume``) continues a run
that was killed, from its own files alone (:mod:`ailc_mj.io.resume`), so that it ends as an
uninterrupted run would.
"""

from __future__ import annotations

import argparse
import os
import signal
import sys
import warnings
from collections.abc import Sequence

from ..config import ConfigError
from . import signals
from .commands import cmd_plot, cmd_presets, cmd_reproduce, cmd_sweep
from .errors import EXIT_HELP, EXIT_USAGE, CommandError, UsageError
from .run import cmd_run

_PYTHON_SHOWWARNING = warnings.showwarning
TYPE_CHECKING = False  # typing itself is not imported: the start-up path stays light
if TYPE_CHECKING:
    from typing import NoReturn, TextIO

# Only the parser, the config and the signal handling are imported here: ``--help``,
# ``presets`` and every error in the arguments or the config answer before numpy, scipy or
# MuJoCo load (0.05 s instead of 0.9 s). The commands import what they run
# (tests/test_startup.py checks it).


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> NoReturn:  # one line, exit 2, like every other error
        raise UsageError(message)


def make_parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog="ailc-mj",
        description="Adaptive iterative learning control on a MuJoCo plant.",
        epilog=EXIT_HELP,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    run = sub.add_parser("run", help="run one AILC experiment")
    run.add_argument("--preset", help="a preset name (see 'ailc-mj presets')")
    run.add_argument("--config", help="a TOML config file")
    run.add_argument("--lam", type=float, help="designed contraction factor, 0 <= lam < 1")
    run.add_argument("--iterations", type=int, help="learning updates (trials 0..K)")
    run.add_argument("--mode", choices=["ailc", "ilc"], help="adaptive, or fixed-parameter ILC")
    run.add_argument("--zeta0", type=float, help="initial estimate of zeta")
    run.add_argument("--omega-n0", dest="omega_n0", type=float, help="initial estimate of omega_n, rad/s")
    run.add_argument("--noise-std", dest="noise_std", type=float, help="sensor noise standard deviation, m")
    run.add_argument("--seed", type=int, help="seed of the sensor noise")
    run.add_argument("--input", help="a .npy file holding the initial input U_0 (N samples, N)")
    run.add_argument(
        "--resume",
        nargs="?",
        const="",
        metavar="DIR",
        help="continue the unfinished run in DIR (or in --out) from its last finished trial, from its own files",
    )
    run.add_argument("--out", help="output directory (default runs/NAME)")
    run.add_argument("--force", action="store_true", help="replace the ailc_mj run in --out (never other files)")
    run.add_argument("--quiet", action="store_true", help="do not print the per-trial table")
    run.add_argument("--no-record", action="store_true", help="do not write the rerun recording DIR/recording.rrd")
    run.set_defaults(func=cmd_run)
    plot = sub.add_parser("plot", help="redraw the figures of a finished run from its saved data")
    plot.add_argument("dir", help="a run directory (written by 'ailc-mj run')")
    plot.add_argument("--out", help="where to write the PNGs (default DIR/figures)")
    plot.set_defaults(func=cmd_plot)
    rep = sub.add_parser("reproduce", help="run every paper case; write figures 3-8 and report.md")
    rep.add_argument("--out", default="reproduction", help="output directory (default ./reproduction)")
    rep.add_argument("--resume", action="store_true", help="continue the reproduction in --out, keeping finished runs")
    rep.add_argument("--force", action="store_true", help="replace the reproduction in --out (never other files)")
    rep.add_argument("--no-record", action="store_true", help="do not write rerun recordings")
    rep.add_argument("--quiet", action="store_true", help="one progress line per run (the default when CI is set)")
    rep.set_defaults(func=cmd_reproduce)
    sw = sub.add_parser("sweep", help="run a sweep of AILC runs (grid and Monte Carlo) into Parquet tables")
    sw.add_argument("spec", help="sweep spec TOML (see ailc_mj.sweep_spec)")
    sw.add_argument("--out", required=True, help="sweep output directory")
    sw.add_argument("--workers", type=int, help="worker processes (default: every core)")
    sw.add_argument("--dask", help="run on Dask: a scheduler address tcp://HOST:PORT, or 'local' for a LocalCluster")
    sw.add_argument("--resume", action="store_true", help="continue the sweep in --out, skipping finished runs")
    sw.add_argument("--force", action="store_true", help="replace the sweep in --out (never other files)")
    sw.add_argument("--chunk-size", dest="chunk_size", type=int, help="runs per task (default: ~16 tasks per worker)")
    sw.add_argument("--no-figures", dest="no_figures", action="store_true", help="skip the heat maps and histograms")
    sw.set_defaults(func=cmd_sweep)
    presets = sub.add_parser("presets", help="list the presets")
    presets.set_defaults(func=cmd_presets)
    return parser


def _read_errors() -> tuple[type[BaseException], ...]:
    """What reading a file that is not what it should be raises: numpy's npz reader raises
    BadZipFile (not a zip), EOFError (empty), KeyError (an array is missing), zlib.error
    (corrupt compressed data), ValueError (a bad header); json raises JSONDecodeError (a
    ValueError); JSON of the wrong shape (a list for a table) raises TypeError or
    AttributeError where it is used."""
    import zipfile
    import zlib

    return (
        OSError,
        ValueError,
        KeyError,
        IndexError,
        TypeError,
        AttributeError,
        EOFError,
        zipfile.BadZipFile,
        zlib.error,
    )


def _reads(args: argparse.Namespace | None) -> str | None:
    """The run or sweep directory a command reads back, if it reads one (resume, plot)."""
    if args is None:
        return None
    if args.command == "run" and args.resume is not None:
        return f"the run in {(args.resume or args.out)!r}"
    if args.command == "plot":
        return f"the run in {args.dir!r}"
    if args.command == "sweep" and args.resume:
        return f"the sweep in {args.out!r}"
    return None


def error_line(exc: BaseException, args: argparse.Namespace | None = None) -> str | None:
    """The one line ``main`` prints for ``exc``, or None for an exception that is a bug.

    Errors in what the user asked for (arguments, config, files, a plant that cannot run)
    are printed; any other exception propagates with its traceback. Reading back a run or
    sweep directory (``--resume``, ``plot``) turns every error of reading a file that is not
    what it should be into one line naming the directory, the error and its message.
    """
    user: list[type[BaseException]] = [UsageError, ConfigError, ValueError, OSError]
    plant = sys.modules.get("ailc_mj.plant")  # PlantError cannot occur before it is imported
    if plant is not None:
        user.append(plant.PlantError)
    text = str(exc)
    if isinstance(exc, KeyError) and exc.args:  # KeyError('dt') prints as "'dt'"
        key = str(exc.args[0])
        text = f"{key!r} is missing" if key.isidentifier() else key
    # one line, whatever the message: its lines joined
    first = " ".join(line.strip() for line in text.splitlines() if line.strip()) or type(exc).__name__
    source = _reads(args)
    own = isinstance(exc, (UsageError, ConfigError)) or type(exc).__module__.startswith("ailc_mj")
    if source is not None and isinstance(exc, _read_errors()) and not own:
        return f"cannot read {source}: {type(exc).__name__}: {first}"
    if isinstance(exc, MemoryError):
        return f"out of memory ({first}); see trial.max_samples and plant.max_steps"
    if isinstance(exc, tuple(user)):
        return first
    return None


def _interrupted(exc: BaseException | None) -> int:
    msg = exc.message if isinstance(exc, signals.Interrupted) else "interrupted"
    print(f"ailc-mj: {msg}", file=sys.stderr)
    return signals.exit_code(exc) if exc is not None else 128 + (signals.received() or signal.SIGINT)


def _show_warning(
    message: Warning | str,
    category: type[Warning],
    filename: str,
    lineno: int,
    file: TextIO | None = None,
    line: str | None = None,
) -> None:
    """ailc_mj's own warnings (MuJoCo's compiler on an MJCF, ...) as one line, like the errors;
    any other warning as Python shows it."""
    if category.__module__.startswith("ailc_mj."):
        print(f"ailc-mj: warning: {message}", file=sys.stderr if file is None else file)
    else:
        _PYTHON_SHOWWARNING(message, category, filename, lineno, file, line)


def main(argv: Sequence[str] | None = None) -> int:
    previous = signals.install()
    shown, warnings.showwarning = warnings.showwarning, _show_warning
    # ailc-mj never renders with MuJoCo: no OpenGL backend for its import (and its workers'),
    # unless the user chose one (ailc_mj.sweep.executors.NO_GL_ENV says why)
    os.environ.setdefault("MUJOCO_GL", "disable")
    args = None
    try:
        try:
            args = make_parser().parse_args(argv)
            args.argv = ["ailc-mj", *(sys.argv[1:] if argv is None else argv)]  # recorded in report.md / summary.md
            return int(args.func(args))
        except KeyboardInterrupt as exc:
            return _interrupted(exc)
        except CommandError as exc:
            print(f"ailc-mj: error: {exc}", file=sys.stderr)
            return exc.code
        except Exception as exc:
            if signals.received() is not None:  # e.g. an import cut short by Ctrl-C
                return _interrupted(None)
            line = error_line(exc, args)
            if line is None:
                raise
            print(f"ailc-mj: error: {line}", file=sys.stderr)
            return EXIT_USAGE
    finally:
        signals.restore(previous)
        warnings.showwarning = shown


if __name__ == "__main__":
    sys.exit(main())
