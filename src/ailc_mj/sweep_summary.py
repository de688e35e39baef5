"""Aggregated statistics of a sweep's runs table, and ``summary.md``.

Runs are grouped by grid point (the grid axes' values); each group reports how its runs
ended and the median (and, over repetitions, the 10-90 % range) of the run metrics of
:func:`ailc_mj.sweep.run_metrics`. Pure functions over plain rows.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from .sweep_spec import SweepSpec

STATUSES = ("converged", "diverged", "max_iterations", "plant_failed")
METRICS = ("rms_final", "rms_ratio", "rms_peak_ratio", "trials_to_converge", "id_error", "sigma_max")

Row = dict[str, Any]


def _num(values: Sequence[Any]) -> np.ndarray:
    return np.array([v if isinstance(v, (int, float)) and v is not None else math.nan for v in values], dtype=float)


def aggregate(rows: Sequence[Row], by: Sequence[str]) -> list[Row]:
    """One row per distinct value of the ``by`` columns (in first-seen order).

    Each has ``n``, ``frac_<status>`` for every status, and ``median_<metric>`` /
    ``p10_<metric>`` / ``p90_<metric>`` over the finite values of each metric.
    """
    groups: dict[tuple[Any, ...], list[Row]] = {}
    for r in rows:
        groups.setdefault(tuple(r[c] for c in by), []).append(r)
    out = []
    for key, members in groups.items():
        agg: Row = dict(zip(by, key, strict=True))
        agg["n"] = len(members)
        for s in STATUSES:
            agg[f"frac_{s}"] = sum(m["status"] == s for m in members) / len(members)
        for metric in METRICS:
            v = _num([m.get(metric) for m in members])
            v = v[np.isfinite(v)]
            for name, q in (("median", 50), ("p10", 10), ("p90", 90)):
                agg[f"{name}_{metric}"] = float(np.percentile(v, q)) if v.size else math.nan
        out.append(agg)
    return out


def _fmt(v: Any) -> str:
    if isinstance(v, float):
        return "nan" if math.isnan(v) else f"{v:.4g}"
    return str(v)


def markdown_table(rows: Sequence[Row], cols: Sequence[str]) -> str:
    lines = ["| " + " | ".join(cols) + " |", "|" + "|".join("---" for _ in cols) + "|"]
    lines += ["| " + " | ".join(_fmt(r.get(c)) for c in cols) + " |" for r in rows]
    return "\n".join(lines)


def summary_markdown(
    spec: SweepSpec,
    rows: Sequence[Row],
    *,
    seconds: float | None = None,
    workers: int | None = None,
    ran: int | None = None,
) -> str:
    """``summary.md``: the sweep, overall outcome, per-axis marginals, per-point table."""
    grid = [a.key for a in spec.grid_axes]
    head = [
        f"# Sweep `{spec.name}`",
        "",
        f"Base `{spec.base}`; {spec.points} grid points x {spec.repetitions} repetitions = {spec.runs} runs; "
        f"{len(rows)} finished.",
    ]
    if spec.random_axes:
        drawn = ", ".join(f"`{a.key}` {a.kind}{list(a.args)}" for a in spec.random_axes)
        head.append(f"Random axes (one draw per run, seed {spec.seed}): {drawn}.")
    if seconds is not None and ran:
        on = f" on {workers} worker(s)" if workers else ""
        head.append(f"This invocation ran {ran} of them in {seconds:.1f} s wall{on}.")
    head.append("")
    head.append(
        "Metrics per run: `rms_final` final error RMS (m); `rms_ratio` final / first trial's RMS; "
        "`rms_peak_ratio` worst / first; `trials_to_converge` trials run when the RMS fell below the "
        "tolerance (NaN if never); `id_error` max relative error of the final estimate; "
        "`sigma_max` of the last learning update for the true plant (< 1: monotonic)."
    )
    cols_status = [f"frac_{s}" for s in STATUSES]
    cols_med = [f"median_{m}" for m in METRICS]
    parts = ["\n".join(head), "## Overall", markdown_table(aggregate(rows, []), ["n", *cols_status, *cols_med])]
    for key in grid:
        parts += [f"## By `{key}`", markdown_table(aggregate(rows, [key]), [key, "n", *cols_status, *cols_med])]
    if len(grid) > 1:
        parts += ["## By grid point", markdown_table(aggregate(rows, grid), [*grid, "n", *cols_status, *cols_med])]
    if spec.repetitions > 1:
        spread = [c for m in ("rms_final", "id_error") for c in (f"p10_{m}", f"median_{m}", f"p90_{m}")]
        parts += [
            "## Spread over repetitions (10 / 50 / 90 %)",
            markdown_table(aggregate(rows, grid), [*grid, *spread]),
        ]
    return "\n\n".join(parts) + "\n"


__all__ = ["aggregate", "markdown_table", "summary_markdown"]
