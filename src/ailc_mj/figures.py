"""Figures (matplotlib, the only module that imports it). Plain data in, files out.

Figures never run anything: they draw tables and arrays that the loop or a sweep wrote.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.colors as mcolors
import matplotlib.pyplot as plt
import numpy as np

# --- sweeps -------------------------------------------------------------------------------
# Heat maps of a sweep's runs table over two grid axes, and histograms of the Monte Carlo
# identification error. Rows are the plain dicts of ``runs.parquet`` (ailc_mj.sweep_store).

SWEEP_MAPS: dict[str, tuple[str, bool]] = {
    # value: (colour-bar label, log colour scale)
    "rms_final": ("final error RMS [m] (median)", True),
    "rms_ratio": ("final / first trial error RMS (median)", True),
    "trials_to_converge": ("trials to converge (median; blank: never)", False),
    "frac_diverged": ("fraction of runs diverged", False),
}


def _cell_value(members: Sequence[dict[str, Any]], value: str) -> float:
    if value.startswith("frac_"):
        status = value.removeprefix("frac_")
        return sum(m["status"] == status for m in members) / len(members)
    v = np.array([m[value] for m in members], dtype=float)
    v = v[np.isfinite(v)]
    return float(np.median(v)) if v.size else math.nan


def _short(v: float) -> str:
    """A cell label of at most four characters."""
    if abs(v) >= 1e3 or (v != 0 and abs(v) < 1e-2):
        return f"{v:.0e}".replace("e+0", "e").replace("e-0", "e-")
    return f"{v:.0f}" if abs(v) >= 100 else f"{v:.2g}"


def sweep_heatmap(
    rows: Sequence[dict[str, Any]],
    *,
    x: str,
    y: str,
    value: str,
    facet: str | None = None,
    log_x: bool = False,
    log_y: bool = False,
    label: str | None = None,
    log_color: bool = False,
    title: str | None = None,
) -> plt.Figure:
    """Heat map of ``value`` (a runs-table column, or ``frac_<status>``) over axes ``x``, ``y``.

    Runs in one cell (repetitions, other axes) are reduced by the median (fractions for
    ``frac_*``). One panel per value of ``facet``. Each cell is annotated with its value.
    """
    xs = sorted({r[x] for r in rows})
    ys = sorted({r[y] for r in rows})
    facets = sorted({r[facet] for r in rows}, key=str) if facet else [None]
    fig, axs = plt.subplots(1, len(facets), figsize=(4.6 * len(facets) + 0.8, 4.2), squeeze=False, sharey=True)
    grids = []
    for f in facets:
        grid = np.full((len(ys), len(xs)), np.nan)
        for i, yv in enumerate(ys):
            for j, xv in enumerate(xs):
                members = [r for r in rows if r[x] == xv and r[y] == yv and (facet is None or r[facet] == f)]
                if members:
                    grid[i, j] = _cell_value(members, value)
        grids.append(grid)
    finite = np.concatenate([g[np.isfinite(g)] for g in grids]) if grids else np.array([])
    if log_color and finite.size and np.all(finite > 0):
        norm: mcolors.Normalize = mcolors.LogNorm(
            vmin=float(finite.min()), vmax=max(float(finite.max()), float(finite.min()) * 1.0001)
        )
    else:
        lo = float(finite.min()) if finite.size else 0.0
        hi = float(finite.max()) if finite.size else 1.0
        norm = mcolors.Normalize(vmin=lo, vmax=hi if hi > lo else lo + 1.0)
    mesh = None
    for ax, f, grid in zip(axs[0], facets, grids, strict=True):
        mesh = ax.imshow(grid, origin="lower", aspect="auto", cmap="viridis", norm=norm)
        ax.set_xticks(range(len(xs)), [f"{v:.3g}" if isinstance(v, float) else str(v) for v in xs], rotation=45)
        ax.set_yticks(range(len(ys)), [f"{v:.3g}" if isinstance(v, float) else str(v) for v in ys])
        ax.set_xlabel(x + (" (log grid)" if log_x else ""))
        if f is not None:
            ax.set_title(f"{facet} = {f}")
        for i in range(len(ys)):
            for j in range(len(xs)):
                v = grid[i, j]
                if np.isfinite(v):
                    ax.text(j, i, _short(v), ha="center", va="center", fontsize=7, color="w")
    axs[0][0].set_ylabel(y + (" (log grid)" if log_y else ""))
    if mesh is not None:
        fig.colorbar(mesh, ax=axs[0].tolist(), label=label or value)
    if title:
        fig.suptitle(title)
    return fig


def id_error_histogram(
    rows: Sequence[dict[str, Any]],
    *,
    columns: Sequence[str] = ("id_error_zeta", "id_error_omega_n"),
    by: str | None = None,
    bins: int = 30,
    title: str | None = None,
) -> plt.Figure:
    """Histograms of the final relative identification errors, one panel per column."""
    groups = sorted({r[by] for r in rows}, key=str) if by else [None]
    fig, axs = plt.subplots(1, len(columns), figsize=(4.8 * len(columns), 3.6), squeeze=False)
    for ax, col in zip(axs[0], columns, strict=True):
        for g in groups:
            v = np.array([r[col] for r in rows if by is None or r[by] == g], dtype=float)
            v = v[np.isfinite(v)]
            if v.size:
                ax.hist(v, bins=bins, alpha=0.6, label=None if g is None else f"{by} = {g}")
        ax.set_xlabel(f"{col}  (hat - true) / true")
        ax.tick_params(axis="x", labelrotation=30)
        ax.set_ylabel("runs")
        if by:
            ax.legend(fontsize=7)
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    return fig


def save_sweep_figures(
    rows: Sequence[dict[str, Any]],
    out: str | Path,
    *,
    grid_axes: Sequence[tuple[str, bool]],
    monte_carlo: bool,
    name: str = "sweep",
) -> list[Path]:
    """The standard pictures of a sweep in ``out``; returns the files written.

    ``grid_axes`` are (key, log-spaced) pairs in spec order: with two or more, heat maps of
    :data:`SWEEP_MAPS` over the first two, one panel per value of the third; with
    ``monte_carlo`` (random axes or repetitions) the identification-error histograms.
    """
    out = Path(out)
    written: list[Path] = []
    if not rows:
        return written
    if len(grid_axes) >= 2:
        (x, lx), (y, ly) = grid_axes[0], grid_axes[1]
        facet = grid_axes[2][0] if len(grid_axes) > 2 else None
        for value, (label, log_color) in SWEEP_MAPS.items():
            if not value.startswith("frac_") and not any(
                isinstance(r[value], (int, float)) and math.isfinite(r[value]) for r in rows
            ):
                continue  # e.g. no run converged: an empty map says nothing
            fig = sweep_heatmap(
                rows,
                x=x,
                y=y,
                value=value,
                facet=facet,
                log_x=lx,
                log_y=ly,
                label=label,
                log_color=log_color,
                title=f"{name}: {label}",
            )
            path = out / f"heatmap_{value}.png"
            fig.savefig(path, dpi=110, bbox_inches="tight")
            plt.close(fig)
            written.append(path)
    if monte_carlo:
        by = grid_axes[0][0] if len(grid_axes) == 1 else None
        fig = id_error_histogram(rows, by=by, title=f"{name}: identification error of the final estimate")
        path = out / "hist_id_error.png"
        fig.savefig(path, dpi=110, bbox_inches="tight")
        plt.close(fig)
        written.append(path)
    return written
