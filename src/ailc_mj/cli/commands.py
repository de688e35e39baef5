"""``ailc-mj plot | reproduce | sweep | presets``: each imports what it runs only when it runs."""

from __future__ import annotations

import argparse
import os
import signal
import sys
from pathlib import Path

from ..config import PRESETS
from . import signals
from .errors import EXIT_FAILED, EXIT_OK, EXIT_PLANT_FAILED, CommandError, UsageError


def in_ci() -> bool:
    """True under a CI service (``CI`` set to 1, true or yes): no per-trial lines, no progress bar.

    The only place ailc_mj reads the environment for what to do; the library takes flags."""
    return os.environ.get("CI", "").lower() in ("1", "true", "yes")


def cmd_plot(args: argparse.Namespace) -> int:
    from ..figures import run_figures
    from ..io import load_run

    run = Path(args.dir)
    out = Path(args.out) if args.out else run / "figures"
    paths = run_figures(load_run(run), out)
    print(f"wrote {len(paths)} figures to {out}")
    return 0


def cmd_reproduce(args: argparse.Namespace) -> int:
    from ..io import kind_of
    from ..paper import reproduce
    from ..plant import PlantError

    out = Path(args.out)
    try:
        reproduce(
            out,
            record=not args.no_record,
            force=args.force,
            resume=args.resume,
            brief=in_ci() or args.quiet,
            command=args.argv,
        )
    except KeyboardInterrupt as exc:
        if kind_of(out) == "reproduction":
            what = f"continue with: ailc-mj reproduce --out {out} --resume"
        else:
            what = f"{out} left as it was"
        raise signals.Interrupted(getattr(exc, "signum", signal.SIGINT), f"interrupted; {what}") from None
    except PlantError as exc:
        raise CommandError(f"plant_failed: {exc}", EXIT_PLANT_FAILED) from None
    return EXIT_OK


def cmd_sweep(args: argparse.Namespace) -> int:
    from ..sweep import load_spec

    spec = load_spec(args.spec)  # before the sweep machinery loads: a bad spec answers at once
    import importlib.util

    if importlib.util.find_spec("pyarrow") is None:  # the tables' format; imported later, when a table is made
        raise UsageError("ailc-mj sweep needs pyarrow: pip install 'ailc_mj[sweep]'")
    try:
        from ..sweep.executors import SweepWorkerError, stop_fork_server
        from ..sweep.runner import check_pool, run_sweep
        from ..sweep.store import SweepStore
    except ImportError as exc:
        raise UsageError(f"ailc-mj sweep needs {exc.name}: pip install 'ailc_mj[sweep]'") from None
    check_pool(args.workers, args.chunk_size)  # before the directory is opened: a refusal changes nothing
    store = SweepStore(args.out)
    store.prepare(spec.to_dict(), resume=args.resume, force=args.force)
    try:
        progress = sys.stderr.isatty() and not in_ci()  # a progress bar on a terminal only
        report = run_sweep(
            spec, store, workers=args.workers, dask=args.dask, chunk_size=args.chunk_size, progress=progress
        )
        # imported here, not above: the workers start without waiting for it (the runner
        # loads it in the background while they run)
        from ..sweep.finish import finish_sweep

        files = finish_sweep(spec, store, report, figures=not args.no_figures, command=args.argv)
    except KeyboardInterrupt as exc:
        store.abort()
        again = f"ailc-mj sweep {args.spec} --out {args.out} --resume"
        if store.dir is not None and store.dir.committed:
            n = len(store.done_runs())
            what = f"{n} of {spec.runs} runs are stored in {args.out}: continue with: {again}"
        else:
            what = f"before the first run finished; {args.out} left as it was"
        raise signals.Interrupted(getattr(exc, "signum", signal.SIGINT), f"interrupted; {what}") from None
    except SweepWorkerError as exc:
        if store.dir is not None and not store.dir.committed:
            store.abort()
            raise CommandError(
                f"a worker process died (killed, or out of memory) before the first run finished; {args.out} left "
                "as it was",
                EXIT_FAILED,
            ) from None
        raise CommandError(str(exc), EXIT_FAILED) from None
    except BaseException:
        store.abort()
        raise
    finally:
        store.close()
        stop_fork_server()  # its workers are done: the command ends with nothing left behind
    print(
        f"{report.runs} runs in {report.seconds:.1f} s ({report.runs_per_second:.2f} runs/s, {report.executor}, "
        f"{report.workers or 'its'} workers); {report.skipped} already done"
    )
    print("wrote " + ", ".join(files))
    return EXIT_OK


def cmd_presets(args: argparse.Namespace) -> int:
    width = max(len(n) for n in PRESETS)
    for name, (desc, _) in PRESETS.items():
        print(f"{name:<{width}}  {desc}")
    return 0


__all__ = ["cmd_plot", "cmd_presets", "cmd_reproduce", "cmd_sweep", "in_ci"]
