"""What a run produces: one record per trial, and the solution holding them all.

Which record is which trial, and what each holds, is the convention of :mod:`ailc_mj._types`:
record ``k`` holds ``U_k``, ``Y_k``, ``e_k`` and the estimate and certificate used to compute
``U_(k+1)``.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from .._types import Array
from ..control import Certificate, LearningLaw
from .problem import LoopOptions, Problem
from .status import IdOutcome, Status

SLIDER_NAMES = ("zeta", "omega_n")
"""The slider's parameters, whose rows keep their flat keys."""

TRIAL_ARRAYS = ("u", "y", "e", "position", "velocity", "next_input")
"""The fields of a :class:`TrialRecord` that grow with N (the rest are scalars or (np,) arrays)."""

RELEASED: Array = np.zeros(0)
"""What a released record (:meth:`TrialRecord.released`) holds in place of its trial arrays."""
RELEASED.flags.writeable = False


@dataclass(frozen=True, eq=False)
class TrialRecord:
    """Everything about trial ``k`` (see the module docstring for which is which).

    Attributes:
      k: trial index.
      u, y, e: ``U_k``, ``Y_k``, ``e_k``: (N,) in N, m, m for the slider; (N, m), (N, p),
        (N, p) for a MIMO plant (:mod:`ailc_mj._types`).
      position, velocity: noise-free plant position (m) and velocity (m/s) (N,); for an MJCF
        plant of nq > 1 coordinates ``qpos`` (N, nq) and ``qvel`` (N, nv).
      next_input: ``U_(k+1)`` (N,), or None if the run stopped before computing it.
      rms_error, max_error: RMS and max-abs of ``e_k``, m.
      input_peak: max-abs of ``U_k``, N.
      saturated: samples of ``U_k`` clipped by the actuator limits.
      estimate, std_errors: ``Phat_k`` and its standard errors (np,).
      id_status: identification outcome (:class:`IdOutcome`: ``FIXED`` in ILC mode,
        ``SKIPPED`` when the run stopped at this trial).
      estimate_accepted: True when this trial's identification produced ``estimate``;
        False when it was carried over (ILC, no information, a poor fit, a stopped run):
        then ``estimate`` and ``std_errors`` are the last accepted ones (or ``Phat_0``).
      certificate: rho and sigma_max of ``I - Gamma_k G`` for the true plant, with their bounds
        and verdict (:class:`ailc_mj.control.Certificate`).
      trial_seconds, controller_seconds: wall time of the plant trial and of the
        controller's work (identification, update, certificate).
      x0: the initial state trial ``k`` started from (2,), (m, m/s); (2 nv,) for an MJCF plant.
    """

    k: int
    u: Array
    y: Array
    e: Array
    position: Array
    velocity: Array
    next_input: Array | None
    rms_error: float
    max_error: float
    input_peak: float
    saturated: int
    estimate: Array
    std_errors: Array
    id_status: IdOutcome
    id_iterations: int
    certificate: Certificate
    trial_seconds: float
    controller_seconds: float
    x0: Array = field(default_factory=lambda: np.zeros(2))
    estimate_accepted: bool = True

    @property
    def kept(self) -> bool:
        """False for a :meth:`released` record, whose trial arrays are gone."""
        return self.y is not RELEASED

    def released(self) -> TrialRecord:
        """This record without its trial arrays (:data:`TRIAL_ARRAYS`, each replaced by
        :data:`RELEASED`; a None ``next_input`` stays None): what a run that keeps only its
        last trial's arrays holds of the older trials (their files hold them; every scalar and
        :meth:`metrics` are unchanged). At N = 1e6 a trial's arrays are 8 N bytes each per
        channel: 76 MiB a trial for the planar arm's five (N, 2) arrays."""
        gone = RELEASED
        nxt = None if self.next_input is None else gone
        return replace(self, u=gone, y=gone, e=gone, position=gone, velocity=gone, next_input=nxt)

    def metrics(self, names: Sequence[str] | None = None) -> dict[str, Any]:
        """The per-trial row of ``summary.json`` (plain floats).

        ``names``: the parameters' names (the family's ``param_names``): then the row also holds
        ``params`` and ``std_errors`` as objects keyed by them. The slider's parameters
        ``(zeta, omega_n)`` (also when ``names`` is None) keep their flat ``zeta_hat``,
        ``omega_n_hat``, ``zeta_se``, ``omega_n_se`` (the sweep's tables and older readers).
        """
        slider = names is None or tuple(names) == SLIDER_NAMES
        flat: dict[str, Any] = {}
        if slider:
            flat = {
                "zeta_hat": float(self.estimate[0]),
                "omega_n_hat": float(self.estimate[1]),
                "zeta_se": float(self.std_errors[0]),
                "omega_n_se": float(self.std_errors[1]),
            }
        keyed: dict[str, Any] = {}
        if names is not None:
            keyed = {
                "params": {n: float(v) for n, v in zip(names, self.estimate, strict=True)},
                "std_errors": {n: float(v) for n, v in zip(names, self.std_errors, strict=True)},
            }
        return {
            "k": self.k,
            "rms_error": self.rms_error,
            "max_error": self.max_error,
            **flat,
            **keyed,
            "input_peak": self.input_peak,
            "saturated": self.saturated,
            **self.certificate.metrics(),
            "id_status": self.id_status.value,
            "id_iterations": self.id_iterations,
            "estimate_accepted": self.estimate_accepted,
            "trial_seconds": self.trial_seconds,
            "controller_seconds": self.controller_seconds,
        }


@dataclass(frozen=True, eq=False)
class RunInfo:
    """What observers learn when a run starts."""

    problem: Problem
    law: LearningLaw
    options: LoopOptions

    @property
    def true_params(self) -> Array | None:
        """The plant's true parameters, if known (:attr:`LoopOptions.true_params`)."""
        return self.options.true_params


@dataclass(frozen=True, eq=False)
class Solution:
    """A finished run: every trial, the status and the input worth keeping.

    Attributes:
      records: one :class:`TrialRecord` per trial run, ``records[k].k == k``.
      status, message: how the run ended, and what to do about it.
      best_k: the trial with the lowest error RMS; ``best_input`` is its ``U``.
      stopped_at: the last trial run.
    """

    info: RunInfo
    records: list[TrialRecord]
    status: Status
    message: str
    best_k: int
    best_input: Array

    @property
    def stopped_at(self) -> int:
        return self.records[-1].k

    def stack(self, name: str) -> Array:
        """``(trials x N)`` (or ``(trials x N x channels)``) array of ``u``, ``y``, ``e``,
        ``position`` or ``velocity``; ValueError if the run released older trials' arrays
        (``keep="last"``: read them from the run's trial files instead)."""
        gone = [r.k for r in self.records if not r.kept]
        if gone:
            raise ValueError(
                f"the arrays of trials {gone[0]}..{gone[-1]} were released (the run kept only its last trial's, "
                'keep="last"); read them from the run directory (ailc_mj.io.rundata.load_trials)'
            )
        return np.stack([getattr(r, name) for r in self.records])

    @property
    def rms(self) -> Array:
        return np.array([r.rms_error for r in self.records])


__all__ = ["RELEASED", "SLIDER_NAMES", "TRIAL_ARRAYS", "RunInfo", "Solution", "TrialRecord"]
