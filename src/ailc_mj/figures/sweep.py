"""Figures of a sweep's runs table (plain row dicts of ``runs.parquet``): heat maps over two grid
axes, and histograms of the Monte Carlo identification error on log bins. Each returns its
figure; :func:`ailc_mj.figures.save` writes it. Which ones a sweep gets: :mod:`ailc_mj.sweep.finish`."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import matplotlib.colors as mcolors
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.figure import Figure

from .._types import Array
from ..loop import Status

SWEEP_MAPS: dict[str, tuple[str, bool]] = {
    # value: (colour-bar label, log colour scale)
    "rms_final": ("final error RMS [m] (median)", True),
    "rms_ratio": ("final / first trial error RMS (median)", True),
    "trials_to_converge": ("trials to converge (median; blank: never)", False),
    "frac_diverged": ("fraction of runs diverged", False),
}


def cell_value(members: Sequence[dict[str, Any]], value: str) -> float:
    if value.startswith("frac_"):
        status = Status(value.removeprefix("frac_"))
        return sum(Status(m["status"]) is status for m in members) / len(members)
    v = np.array([m[value] for m in members], dtype=float)
    v = v[np.isfinite(v)]
    return float(np.median(v)) if v.size else math.nan


def short(v: float) -> str:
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
) -> Figure:
    """Heat map of ``value`` (a runs-table column, or ``frac_<status>``) over axes ``x``, ``y``.

    Runs in one cell (repetitions, other axes) are reduced by the median (fractions for
    ``frac_*``). One panel per value of ``facet``. Each cell is annotated with its value.
    """
    xs = sorted({r[x] for r in rows})
    ys = sorted({r[y] for r in rows})
    facets = sorted({r[facet] for r in rows}, key=str) if facet else [None]
    fig, axs = plt.subplots(
        1, len(facets), figsize=(4.6 * len(facets) + 0.8, 4.2), squeeze=False, sharey=True, layout="constrained"
    )
    grids = []
    for f in facets:
        grid = np.full((len(ys), len(xs)), np.nan)
        for i, yv in enumerate(ys):
            for j, xv in enumerate(xs):
                members = [r for r in rows if r[x] == xv and r[y] == yv and (facet is None or r[facet] == f)]
                if members:
                    grid[i, j] = cell_value(members, value)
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
                    ax.text(j, i, short(v), ha="center", va="center", fontsize=7, color="w")
    axs[0][0].set_ylabel(y + (" (log grid)" if log_y else ""))
    if mesh is not None:
        fig.colorbar(mesh, ax=axs[0].tolist(), label=label or value)
    if title:
        fig.suptitle(title)
    return fig


@dataclass(frozen=True)
class LogBins:
    """Log-spaced histogram bins for magnitudes, and what falls outside them.

    Attributes:
      edges: bin edges, log-spaced, whole decades (``per_decade`` bins each).
      inside: the values plotted (finite, ``edges[0] <= v <= edges[-1]``).
      below: positive values below ``edges[0]`` (the range spans at most ``max_decades``).
      zeros: values exactly 0 (no place on a log axis).
      nonfinite: NaN or infinite values.
    """

    edges: Array
    inside: Array
    below: int
    zeros: int
    nonfinite: int

    @property
    def outside(self) -> int:
        return self.below + self.zeros + self.nonfinite


def log_bins(values: Sequence[float] | Array, *, per_decade: int = 4, max_decades: int = 12) -> LogBins:
    """Bins over whole decades from the largest magnitude down to the smallest (at most ``max_decades``).

    Linear bins put a 1e-4 cluster and a single outlier at 50 into one bar and one bar; on a
    log axis each keeps its own. Values below the range, zeros and non-finite values are
    counted, not dropped silently.
    """
    v = np.abs(np.asarray(values, dtype=float))
    finite = np.isfinite(v)
    nonfinite = int(np.sum(~finite))
    v = v[finite]
    zeros = int(np.sum(v == 0.0))
    pos = v[v > 0.0]
    if pos.size == 0:
        return LogBins(np.array([0.1, 1.0]), pos, 0, zeros, nonfinite)
    hi = math.ceil(math.log10(float(pos.max())))
    lo = max(math.floor(math.log10(float(pos.min()))), hi - max_decades)
    if hi <= lo:
        hi = lo + 1
    edges = np.logspace(lo, hi, (hi - lo) * per_decade + 1)
    inside = pos[pos >= edges[0]]
    return LogBins(edges, inside, int(pos.size - inside.size), zeros, nonfinite)


def id_error_histogram(
    rows: Sequence[dict[str, Any]],
    *,
    columns: Sequence[str] = ("id_error_zeta", "id_error_omega_n"),
    by: str | None = None,
    per_decade: int = 4,
    title: str | None = None,
) -> Figure:
    """Histograms of the final relative identification errors, one panel per column, log axis.

    Magnitudes ``|hat - true| / true`` on log-spaced bins (:func:`log_bins`), stacked by sign
    (under- and over-estimates) or, with ``by``, one outline per group. Each panel states how
    many values lie outside the plotted range (below it, exactly 0, not finite). Pass only
    runs that identify: fixed-parameter ILC never does (its "estimate" is Phat0).
    """
    groups = sorted({r[by] for r in rows}, key=str) if by else [None]
    fig, axs = plt.subplots(1, len(columns), figsize=(5.2 * len(columns), 3.9), squeeze=False)
    for ax, col in zip(axs[0], columns, strict=True):
        raw = np.array([r[col] for r in rows], dtype=float)
        bins = log_bins(raw, per_decade=per_decade)
        if by is None:
            shown = raw[np.isfinite(raw) & (np.abs(raw) >= bins.edges[0])]
            ax.hist(
                [-shown[shown < 0], shown[shown > 0]],
                bins=bins.edges,
                stacked=True,
                color=["tab:blue", "tab:orange"],
                label=["hat < true", "hat > true"],
            )
        else:
            for g in groups:
                v = np.abs(np.array([r[col] for r in rows if r[by] == g], dtype=float))
                v = v[np.isfinite(v) & (v >= bins.edges[0])]
                if v.size:
                    ax.hist(v, bins=bins.edges, histtype="step", lw=1.5, label=f"{by} = {g}")
        ax.set_xscale("log")
        ax.set_xlim(bins.edges[0], bins.edges[-1])
        ax.set_xlabel(f"|{col}| = |hat - true| / true  (log bins)")
        ax.set_ylabel("runs")
        # the legend below the two-line note, which spans the axes' width
        ax.legend(fontsize=7, loc="upper right", bbox_to_anchor=(1.0, 0.86))
        ax.text(
            0.02,
            0.97,
            f"{raw.size} runs, {bins.inside.size} plotted"
            + (f", largest {float(bins.inside.max()):.2g}" if bins.inside.size else "")
            + f"\noutside the plotted range: {bins.below} below "
            f"{bins.edges[0]:.0e}, {bins.zeros} exactly 0, {bins.nonfinite} not finite",
            transform=ax.transAxes,
            va="top",
            fontsize=7,
        )
        ax.set_ylim(0, ax.get_ylim()[1] * 1.5)  # room for the note and the legend
    if title:
        fig.suptitle(title)
    return fig


__all__ = ["SWEEP_MAPS", "LogBins", "id_error_histogram", "log_bins", "sweep_heatmap"]
