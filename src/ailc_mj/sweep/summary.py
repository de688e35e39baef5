"""Aggregated statistics of a sweep's runs table, and ``summary.md``.

Statistics are never pooled over AILC and fixed-parameter ILC runs: every table is split by
``mode`` first (a median over both belongs to neither), then by run status, by grid axis or
by grid point. Each group reports how its runs ended and the median and 10-90 % range of the
run metrics of :func:`ailc_mj.sweep.run_metrics`. Identification statistics (``id_error``,
``id_z``) are taken only over runs that identify (AILC: ``id_status`` not ``"fixed"``), with
counts per identification status. Pure functions over plain rows.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from ..loop import IdOutcome, Status
from .spec import Row, SweepSpec

METRICS = ("rms_final", "rms_ratio", "rms_peak_ratio", "trials_to_converge", "sigma_max")
ID_METRICS = ("id_error", "id_z")  # over runs that identify only
MODE_AXIS = "controller.mode"


def mode_of(row: Row) -> str:
    """The run's mode: its ``mode`` column, else its ``controller.mode`` axis value, else "n/a"."""
    return str(row.get("mode") or row.get(MODE_AXIS) or "n/a")


def identifies(row: Row) -> bool:
    """Does the run identify its model? (AILC does; fixed-parameter ILC keeps ``Phat0``.)

    By its mode when known, else by its ``id_status`` (``"fixed"``: never identified).
    """
    mode = mode_of(row)
    if mode != "n/a":
        return mode == "ailc"
    return IdOutcome(row.get("id_status", "fixed")) is not IdOutcome.FIXED


def _num(values: Sequence[Any]) -> np.ndarray:
    return np.array(
        [v if isinstance(v, (int, float)) and not isinstance(v, bool) else math.nan for v in values], dtype=float
    )


def _stats(agg: Row, metric: str, values: Sequence[Any]) -> None:
    v = _num(values)
    v = v[np.isfinite(v)]
    # one call for the three (each q interpolated alone: the same values as three calls)
    qs = np.percentile(v, (50, 10, 90)) if v.size else np.full(3, math.nan)
    for name, q in zip(("median", "p10", "p90"), qs, strict=True):
        agg[f"{name}_{metric}"] = float(q)
    agg[f"max_{metric}"] = float(v.max()) if v.size else math.nan


def _key(row: Row, c: str) -> Any:
    return mode_of(row) if c == "mode" else row.get(c)


def aggregate(rows: Sequence[Row], by: Sequence[str]) -> list[Row]:
    """One row per distinct value of the ``by`` columns (in first-seen order).

    ``"mode"`` in ``by`` groups by :func:`mode_of`. Each group has ``n``, ``frac_<status>``
    for every status, ``median_`` / ``p10_`` / ``p90_`` / ``max_<metric>`` over the finite
    values of each of :data:`METRICS`, and the same for :data:`ID_METRICS` over its runs that
    identify only (``n_identify`` of them; NaN when none does).
    """
    groups: dict[tuple[Any, ...], list[Row]] = {}
    for r in rows:
        groups.setdefault(tuple(_key(r, c) for c in by), []).append(r)
    out = []
    for key, members in groups.items():
        agg: Row = dict(zip(by, key, strict=True))
        agg["n"] = len(members)
        for s in Status:
            agg[f"frac_{s.value}"] = sum(Status(m["status"]) is s for m in members) / len(members)
        for metric in METRICS:
            _stats(agg, metric, [m.get(metric) for m in members])
        ident = [m for m in members if identifies(m)]
        agg["n_identify"] = len(ident)
        for metric in ID_METRICS:
            _stats(agg, metric, [m.get(metric) for m in ident])
        out.append(agg)
    return out


def id_status_table(rows: Sequence[Row]) -> list[Row]:
    """Per final identification status, over the runs that identify: counts and id-error statistics.

    Each row: ``mode``, ``id_status``, ``n``, ``runs_with_rejected`` (runs in which the loop
    did not accept at least one estimate), ``n_id_error_gt_1pct`` and ``n_id_z_gt_5`` (final
    estimates off by more than 1 % / 5 standard errors), and the id-error statistics.
    """
    ident = [r for r in rows if identifies(r)]
    out = []
    for agg in aggregate(ident, ["mode", "id_status"]):
        members = [r for r in ident if mode_of(r) == agg["mode"] and r.get("id_status") == agg["id_status"]]
        err, z = _num([m.get("id_error") for m in members]), _num([m.get("id_z") for m in members])
        agg["runs_with_rejected"] = sum(bool(m.get("id_rejected")) for m in members)
        agg["n_id_error_gt_1pct"] = int(np.sum(err > 0.01))
        agg["n_id_z_gt_5"] = int(np.sum(z > 5.0))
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
    command: Sequence[str] | str | None = None,
) -> str:
    """``summary.md``: provenance, per-mode and per-status statistics, identification, per axis and point."""
    from ..io.provenance import describe

    grid = [a.key for a in spec.grid_axes if a.key != MODE_AXIS]
    head = [
        f"# Sweep `{spec.name}`",
        "",
        f"This summary was {describe(command)}.",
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
        "tolerance (NaN if never); `sigma_max` of the last learning update for the true plant (< 1: "
        "monotonic); `id_error` max relative error of the final estimate and `id_z` its largest error in "
        "standard errors, both over the runs that identify only (AILC; NaN for fixed-parameter ILC, which "
        "keeps Phat0; `id_z` means something with sensor noise: without it the standard errors come from "
        "rounding). Statistics are per mode (AILC and ILC are never pooled); `median`, `p10`, `p90` "
        "over the finite values of the group."
    )
    fracs = [f"frac_{s.value}" for s in Status]
    meds = [f"median_{m}" for m in (*METRICS, *ID_METRICS)]
    by_mode = aggregate(rows, ["mode"])
    parts = [
        "\n".join(head),
        "## By mode",
        markdown_table(by_mode, ["mode", "n", *fracs, *meds]),
        "## By mode and run status",
        markdown_table(
            aggregate(rows, ["mode", "status"]),
            [
                "mode",
                "status",
                "n",
                *(f"{s}_{m}" for m in ("rms_final", "sigma_max") for s in ("p10", "median", "p90")),
                "median_rms_ratio",
                "n_identify",
                "median_id_error",
                "p90_id_error",
            ],
        ),
    ]
    ids = id_status_table(rows)
    parts.append("## Identification (runs that identify only), by final identification status")
    if ids:
        parts.append(
            markdown_table(
                ids,
                [
                    "mode",
                    "id_status",
                    "n",
                    "runs_with_rejected",
                    "p10_id_error",
                    "median_id_error",
                    "p90_id_error",
                    "max_id_error",
                    "n_id_error_gt_1pct",
                    "median_id_z",
                    "max_id_z",
                    "n_id_z_gt_5",
                ],
            )
        )
    else:
        parts.append("No run identifies its model (every run is fixed-parameter ILC).")
    for key in grid:
        parts += [
            f"## By mode and `{key}`",
            markdown_table(aggregate(rows, ["mode", key]), ["mode", key, "n", *fracs, *meds]),
        ]
    if len(grid) > 1:
        parts += [
            "## By mode and grid point",
            markdown_table(aggregate(rows, ["mode", *grid]), ["mode", *grid, "n", *fracs, *meds]),
        ]
    if spec.repetitions > 1:
        spread = [c for m in ("rms_final", "id_error") for c in (f"p10_{m}", f"median_{m}", f"p90_{m}")]
        parts += [
            "## Spread over repetitions (10 / 50 / 90 %)",
            markdown_table(aggregate(rows, ["mode", *grid]), ["mode", *grid, "n", *spread]),
        ]
    return "\n\n".join(parts) + "\n"


__all__ = [
    "ID_METRICS",
    "METRICS",
    "aggregate",
    "id_status_table",
    "identifies",
    "markdown_table",
    "mode_of",
    "summary_markdown",
]
