"""The command line: ``ailc-mj run | presets | plot | reproduce``.

Errors in the user's input print one line, ``ailc-mj: error: ...``, and exit with code 2.
"""

from __future__ import annotations

import argparse
import math
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any, TextIO

from .config import PRESETS, ConfigError, ExperimentConfig, load_toml, preset_config, with_overrides
from .experiment import build
from .loop import RunInfo, Solution, TrialRecord
from .plant import PlantError
from .storage import OutputDirError, RunWriter, prepare_output_dir


class UsageError(Exception):
    """A problem with what the user asked for; printed as one line, exit code 2."""


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:  # one line, exit 2, like every other error
        raise UsageError(message)


class TablePrinter:
    """Observer printing one row per trial."""

    COLUMNS = ("k", "rms_err[m]", "max_err[m]", "zeta_hat", "omega_n_hat", "u_peak[N]", "rho", "sigma_max")

    def __init__(self, stream: TextIO | None = None) -> None:
        self.stream = stream if stream is not None else sys.stdout

    def on_start(self, info: RunInfo) -> None:
        truth = info.true_params
        if truth is not None:
            print(f"true plant: zeta = {truth[0]:.6g}, omega_n = {truth[1]:.6g} rad/s", file=self.stream)
        print("  ".join(f"{c:>11}" for c in self.COLUMNS), file=self.stream, flush=True)

    def on_trial(self, r: TrialRecord) -> None:
        vals = [
            f"{r.k:>11d}",
            *(_fmt(v) for v in (r.rms_error, r.max_error, r.estimate[0], r.estimate[1], r.input_peak)),
            *(_fmt(v) for v in (r.certificate.spectral_radius, r.certificate.sigma_max)),
        ]
        print("  ".join(vals), file=self.stream, flush=True)

    def on_finish(self, sol: Solution) -> None:
        print(f"status: {sol.status.value} ({sol.message})", file=self.stream, flush=True)


def _fmt(v: float) -> str:
    return f"{v:>11.4e}" if math.isfinite(v) else f"{'nan' if math.isnan(v) else 'inf':>11}"


def _config_from_args(args: argparse.Namespace) -> ExperimentConfig:
    if (args.preset is None) == (args.config is None):
        raise UsageError("give exactly one of --preset NAME or --config FILE")
    config = preset_config(args.preset) if args.preset else load_toml(args.config)
    overrides: dict[str, Any] = {}
    for flag, key in (
        ("lam", "controller.lam"),
        ("iterations", "trial.iterations"),
        ("mode", "controller.mode"),
        ("zeta0", "controller.zeta0"),
        ("omega_n0", "controller.omega_n0"),
        ("noise_std", "plant.noise_std"),
        ("seed", "trial.seed"),
    ):
        value = getattr(args, flag)
        if value is not None:
            overrides[key] = value
    return with_overrides(config, overrides) if overrides else config


def cmd_run(args: argparse.Namespace) -> int:
    config = _config_from_args(args)
    out = Path(args.out) if args.out else Path("runs") / config.name
    exp = build(config)
    prepare_output_dir(out, force=args.force)
    observers: list[Any] = [RunWriter(out, config=config.to_dict())]
    if args.no_record:
        (out / "recording.rrd").unlink(missing_ok=True)  # never leave an earlier run's recording
    else:
        from .recording import Recorder

        geometry = getattr(exp.plant, "geometry", None)
        observers.append(Recorder(out / "recording.rrd", geometry=geometry() if geometry else None, name=config.name))
    if not args.quiet:
        observers.append(TablePrinter())
    sol = exp.run(observers)
    print(
        f"wrote {out}/summary.json and {out}/trials.npz"
        + ("" if args.no_record else f"; recording {out}/recording.rrd")
    )
    return 0 if sol.status.value != "plant_failed" else 1


def cmd_plot(args: argparse.Namespace) -> int:
    from .figures import load_run, run_figures

    run = Path(args.dir)
    out = Path(args.out) if args.out else run / "figures"
    paths = run_figures(load_run(run), out)
    print(f"wrote {len(paths)} figures to {out}")
    return 0


def cmd_reproduce(args: argparse.Namespace) -> int:
    import os

    from .reproduce import reproduce

    ci = os.environ.get("CI", "").lower() in ("1", "true", "yes")
    reproduce(Path(args.out), record=not args.no_record, force=args.force, brief=ci or args.quiet)
    return 0


def cmd_presets(args: argparse.Namespace) -> int:
    width = max(len(n) for n in PRESETS)
    for name, (desc, _) in PRESETS.items():
        print(f"{name:<{width}}  {desc}")
    return 0


def make_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="ailc-mj", description="Adaptive iterative learning control on a MuJoCo plant.")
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
    run.add_argument("--out", help="output directory (default runs/NAME)")
    run.add_argument("--force", action="store_true", help="write into a non-empty directory that is not a run")
    run.add_argument("--quiet", action="store_true", help="do not print the per-trial table")
    run.add_argument("--no-record", action="store_true", help="do not write the rerun recording DIR/recording.rrd")
    run.set_defaults(func=cmd_run)
    plot = sub.add_parser("plot", help="redraw the figures of a finished run from its saved data")
    plot.add_argument("dir", help="a run directory (written by 'ailc-mj run')")
    plot.add_argument("--out", help="where to write the PNGs (default DIR/figures)")
    plot.set_defaults(func=cmd_plot)
    rep = sub.add_parser("reproduce", help="run every paper case; write figures 3-8 and report.md")
    rep.add_argument("--out", default="reproduction", help="output directory (default ./reproduction)")
    rep.add_argument("--force", action="store_true", help="write into a non-empty directory")
    rep.add_argument("--no-record", action="store_true", help="do not write rerun recordings")
    rep.add_argument("--quiet", action="store_true", help="one progress line per run (the default when CI is set)")
    rep.set_defaults(func=cmd_reproduce)
    presets = sub.add_parser("presets", help="list the presets")
    presets.set_defaults(func=cmd_presets)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    try:
        args = make_parser().parse_args(argv)
        return int(args.func(args))
    except (UsageError, ConfigError, OutputDirError, PlantError, ValueError, OSError) as exc:
        msg = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        print(f"ailc-mj: error: {msg}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
