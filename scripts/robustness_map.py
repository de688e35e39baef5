"""Robustness map: AILC and fixed-parameter ILC from a 10 x 10 log grid of initial estimates.

For every ``Phat0 = (zeta0, omega_n0)`` of a 10 x 10 log-spaced grid over [0.01, 10]^2, on
the MuJoCo plant (truth zeta = 0.1, omega_n = 0.2 rad/s), noise-free, lambda = 0.5, the
paper's reference:

- AILC (identify after every trial, inverse law): does the error RMS fall below 1e-6 m
  within 30 trials (trials 0..29), and at which trial;
- fixed-parameter ILC (same law, Phat0 kept): how the run ends (converged, diverged by the
  guard, max_iterations, plant_failed).

Both on the paper grid (dt = 0.01 s, N = 1000) and the fine grid (dt = 0.001 s, N = 10000).

Writes ``OUT/robustness_map.csv`` (one row per start, grid and mode), ``OUT/robustness_map.md``
(summary table) and ``OUT/robustness_map.png`` (heat maps). Usage::

    python scripts/robustness_map.py [--out scripts/results/robustness] [--workers 2] [--grids paper,fine]
"""

from __future__ import annotations

import argparse
import csv
import math
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

from ailc_mj.config import preset_config, with_overrides
from ailc_mj.experiment import build

GRIDS = {"paper": "paper-case1", "fine": "paper-case1-fine"}
TRIALS = 30  # trials 0..29: 29 learning updates
TOL = 1e-6
LAM = 0.5


def one_run(job: tuple[str, str, float, float]) -> dict[str, object]:
    grid, mode, zeta0, wn0 = job
    cfg = with_overrides(
        preset_config(GRIDS[grid]),
        {
            "controller.zeta0": zeta0,
            "controller.omega_n0": wn0,
            "controller.lam": LAM,
            "controller.mode": mode,
            "plant.noise_std": 0.0,
            "trial.iterations": TRIALS - 1,
            "trial.tolerance": TOL,
        },
    )
    t0 = time.perf_counter()
    sol = build(cfg).run()
    rms = sol.rms
    finite = rms[np.isfinite(rms)]
    return {
        "grid": grid,
        "mode": mode,
        "zeta0": zeta0,
        "omega_n0": wn0,
        "status": sol.status.value,
        "trials_run": len(sol.records),
        "converged_at": sol.stopped_at if sol.status.value == "converged" else -1,
        "final_rms": float(rms[-1]),
        "peak_rms": float(finite.max()) if finite.size else math.nan,
        "zeta_hat": float(sol.records[-1].estimate[0]),
        "omega_n_hat": float(sol.records[-1].estimate[1]),
        "seconds": time.perf_counter() - t0,
    }


def heat_maps(rows: list[dict[str, object]], grids: list[str], axis: np.ndarray, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.colors import ListedColormap

    fig, axes = plt.subplots(len(grids), 2, figsize=(11, 4.6 * len(grids)), squeeze=False)
    codes = {"converged": 0, "max_iterations": 1, "diverged": 2, "plant_failed": 3}
    cmap_status = ListedColormap(["#4caf50", "#ffc107", "#e53935", "#6a1b9a"])
    extent = (-0.5, len(axis) - 0.5, -0.5, len(axis) - 0.5)
    labels = [f"{v:.2g}" for v in axis]
    for gi, grid in enumerate(grids):
        ailc = np.full((len(axis), len(axis)), np.nan)
        ilc = np.full((len(axis), len(axis)), np.nan)
        for r in rows:
            if r["grid"] != grid:
                continue
            i = int(np.argmin(np.abs(np.log(axis) - math.log(float(r["omega_n0"])))))
            j = int(np.argmin(np.abs(np.log(axis) - math.log(float(r["zeta0"])))))
            if r["mode"] == "ailc":
                ailc[i, j] = r["converged_at"] if r["status"] == "converged" else np.nan
            else:
                ilc[i, j] = codes[str(r["status"])]
        ax = axes[gi, 0]
        im = ax.imshow(ailc, origin="lower", cmap="viridis", extent=extent)
        for i in range(len(axis)):
            for j in range(len(axis)):
                txt = "x" if np.isnan(ailc[i, j]) else f"{int(ailc[i, j])}"
                ax.text(j, i, txt, ha="center", va="center", color="white", fontsize=7)
        fig.colorbar(im, ax=ax, label="trial at which RMS < 1e-6 m")
        ax.set_title(f"AILC, lambda = {LAM}, {grid} grid\nconvergence trial (x: not within {TRIALS})", fontsize=10)
        ax = axes[gi, 1]
        ax.imshow(ilc, origin="lower", cmap=cmap_status, vmin=-0.5, vmax=3.5, extent=extent)
        ax.set_title(
            f"fixed-parameter ILC, {grid} grid\ngreen converged, amber max iterations, red diverged (guard)",
            fontsize=10,
        )
        for a in axes[gi]:
            a.set_xticks(range(len(axis)), labels, rotation=60, fontsize=7)
            a.set_yticks(range(len(axis)), labels, fontsize=7)
            a.set_xlabel("zeta0")
            a.set_ylabel("omega_n0 [rad/s]")
            truth = (
                math.log(0.1 / axis[0]) / math.log(axis[1] / axis[0]),
                math.log(0.2 / axis[0]) / math.log(axis[1] / axis[0]),
            )
            a.plot(*truth, marker="*", color="white", markeredgecolor="black", markersize=12)
    fig.tight_layout()
    fig.savefig(path, dpi=110)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="scripts/results/robustness")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--grids", default="paper,fine")
    ap.add_argument("--size", type=int, default=10, help="points per axis")
    ap.add_argument("--replot", action="store_true", help="only redraw the heat map from OUT/robustness_map.csv")
    args = ap.parse_args()
    if args.replot:
        with (Path(args.out) / "robustness_map.csv").open() as fh:
            rows = [{**r, "converged_at": int(r["converged_at"])} for r in csv.DictReader(fh)]
        grids = list(dict.fromkeys(str(r["grid"]) for r in rows))
        heat_maps(rows, grids, np.logspace(-2, 1, args.size), Path(args.out) / "robustness_map.png")
        return
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    grids = args.grids.split(",")
    axis = np.logspace(-2, 1, args.size)
    jobs = [(g, m, float(z), float(w)) for g in grids for m in ("ailc", "ilc") for w in axis for z in axis]
    t0 = time.perf_counter()
    with ProcessPoolExecutor(args.workers) as pool:
        rows = list(pool.map(one_run, jobs, chunksize=2))
    wall = time.perf_counter() - t0
    with (out / "robustness_map.csv").open("w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    lines = [
        f"# Robustness map (MuJoCo plant, lambda = {LAM}, noise-free, {args.size} x {args.size} log grid over "
        f"[0.01, 10]^2, tolerance {TOL:g} m within {TRIALS} trials)",
        "",
        "| grid | mode | starts | converged | worst convergence trial | diverged (guard) | plant failed |"
        " max iterations | wall s |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for g in grids:
        for m in ("ailc", "ilc"):
            sel = [r for r in rows if r["grid"] == g and r["mode"] == m]
            conv = [r for r in sel if r["status"] == "converged"]
            worst = max((int(r["converged_at"]) for r in conv), default=-1)
            count = {s: sum(r["status"] == s for r in sel) for s in ("diverged", "plant_failed", "max_iterations")}
            lines.append(
                f"| {g} | {m} | {len(sel)} | {len(conv)} ({len(conv) / len(sel):.0%}) | {worst} | "
                f"{count['diverged']} ({count['diverged'] / len(sel):.0%}) | {count['plant_failed']} | "
                f"{count['max_iterations']} | {sum(float(r['seconds']) for r in sel):.0f} |"
            )
    lines += ["", f"total wall time {wall:.0f} s with {args.workers} workers"]
    (out / "robustness_map.md").write_text("\n".join(lines) + "\n")
    heat_maps(rows, grids, axis, out / "robustness_map.png")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
