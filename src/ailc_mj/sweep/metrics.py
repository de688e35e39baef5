"""A run's row of the sweep's runs table: identifying columns, the truth, the status and the
summary metrics (statistics of them: :mod:`ailc_mj.sweep.summary`)."""

from __future__ import annotations

import math

import numpy as np

from ..experiment import Experiment
from ..loop import IdOutcome, Solution, Status
from .spec import Row, RunSpec

# per-trial keys the identification / certificate may add (issue 8); copied into the run's row
# (from the last learning update, like spectral_radius / sigma_max) when the trial rows have them
TIMING = ("trial_seconds", "controller_seconds")  # wall times: kept out of the tables
_OPTIONAL_CERT_KEYS = ("rho_lower", "rho_upper", "sigma_lower", "sigma_upper", "verdict", "freq_sup")


SLIDER = ("zeta", "omega_n")


def param_columns(names: tuple[str, ...], estimate: np.ndarray, std_errors: np.ndarray) -> Row:
    """Flat table columns of a general model's estimate, by the unknowns' names: ``NAME_hat``
    and ``NAME_se`` (Parquet has no objects; the slider's ``zeta_hat`` ... are the same rule).
    None for the slider, whose columns :meth:`TrialRecord.metrics` already writes."""
    if tuple(names) == SLIDER:
        return {}
    out: Row = {}
    for n, v, s in zip(names, estimate, std_errors, strict=True):
        out[f"{n}_hat"] = float(v)
        out[f"{n}_se"] = float(s)
    return out


def _z_score(est: np.ndarray, truth: np.ndarray, se: np.ndarray) -> float:
    """max_j |hat_j - true_j| / se_j: how many standard errors the estimate is off (NaN without them)."""
    se = np.asarray(se, dtype=float)
    if not np.all(np.isfinite(se) & (se > 0)):
        return math.nan
    return float(np.max(np.abs(est - truth) / se))


def run_metrics(run: RunSpec, exp: Experiment, sol: Solution) -> Row:
    """The run's row: identifying columns, the truth, the status and the summary metrics.

    ``mode`` is ``"ailc"`` or ``"ilc"`` (summaries never pool the two); ``trials_to_converge``
    is the number of trials run when the run converged (NaN otherwise); ``id_error_*`` are
    relative errors of the final estimate, ``(hat - true) / true`` (for ILC, of ``Phat0``,
    which is never identified); ``id_status`` is the outcome of the last identification made
    (``"fixed"`` for ILC), ``id_rejected`` the number of trials whose estimate the loop did not
    accept (a fit made and not used: ``estimate_accepted`` False on a poor fit, not on a trial
    without information or in ILC; 0 when the loop reports no such key);
    ``zeta_se``/``omega_n_se`` are the final estimate's standard errors and ``id_z`` its largest
    error in standard errors, ``max_j |hat_j - true_j| / se_j`` (NaN without standard errors);
    ``spectral_radius``/``sigma_max`` certify the last gain computed. A general MJCF's
    unknowns have their columns by name instead (``true_NAME``, ``NAME_hat``, ``NAME_se``,
    ``id_error_NAME``): never the slider's names on another model's parameters.
    """
    recs = sol.records
    rms = np.array([r.rms_error for r in recs])
    truth = np.asarray(exp.true_params, dtype=float)
    last = recs[-1]
    cert_rec = next((r for r in reversed(recs) if math.isfinite(r.certificate.spectral_radius)), None)
    cert = cert_rec.certificate if cert_rec else None
    est = last.estimate
    rel = (est - truth) / truth
    rows = [r.metrics() for r in recs]
    mode = exp.config.controller.mode
    ident = (
        IdOutcome.FIXED
        if mode == "ilc"
        else next((r.id_status for r in reversed(recs) if r.id_status.identified), recs[-1].id_status)
    )
    names = tuple(exp.problem.param_names)
    if names == SLIDER:
        params: Row = {
            "true_zeta": float(truth[0]),
            "true_omega_n": float(truth[1]),
        }
    else:  # a general MJCF's unknowns, by name (never under the slider's names)
        params = {f"true_{n}": float(t) for n, t in zip(names, truth, strict=True)}
        params.update(param_columns(names, est, last.std_errors))
        params.update({f"id_error_{n}": float(e) for n, e in zip(names, rel, strict=True)})
    row: Row = {
        **run.row(),
        "mode": mode,
        "status": sol.status.value,
        "message": sol.message,
        "trials": len(recs),
        **params,
        "rms_first": float(rms[0]),
        "rms_final": float(rms[-1]),
        "rms_best": float(rms[sol.best_k]),
        "best_k": sol.best_k,
        "rms_ratio": float(rms[-1] / rms[0]) if rms[0] > 0 else math.nan,
        "rms_peak_ratio": float(np.max(rms) / rms[0]) if rms[0] > 0 else math.nan,
        "trials_to_converge": float(len(recs)) if sol.status is Status.CONVERGED else math.nan,
        **(
            {
                "zeta_hat": float(est[0]),
                "omega_n_hat": float(est[1]),
                "id_error_zeta": float(rel[0]),
                "id_error_omega_n": float(rel[1]),
            }
            if names == SLIDER
            else {}
        ),
        "id_error": float(np.max(np.abs(rel))),
        **({"zeta_se": float(last.std_errors[0]), "omega_n_se": float(last.std_errors[1])} if names == SLIDER else {}),
        "id_z": _z_score(est, truth, last.std_errors),
        "id_status": ident.value,
        "id_rejected": sum(not r.estimate_accepted and r.id_status.fitted for r in recs),
        "spectral_radius": cert.spectral_radius if cert else math.nan,
        "sigma_max": cert.sigma_max if cert else math.nan,
        "input_peak": float(max(r.input_peak for r in recs)),
        "saturated": int(sum(r.saturated for r in recs)),
    }
    if cert_rec is not None:
        m = rows[cert_rec.k - recs[0].k]
        row.update({k: m[k] for k in _OPTIONAL_CERT_KEYS if k in m})
    return row


__all__ = ["TIMING", "run_metrics"]
