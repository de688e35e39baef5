"""The AILC loop's body, one trial at a time: identify, rebuild the gain, update the input.

After trial ``k`` (convention of :mod:`ailc_mj._types`) the controller identifies ``Phat_k``
from the data (AILC) or keeps ``Phat_0`` (fixed-parameter ILC), builds the law for the model
``Ghat(Phat_k)`` and computes ``U_(k+1) = U_k + Gamma_k e_k``. An identification that does
not explain the data to the noise level (``poor_fit``) or carries no information is not
used: then ``Phat_k = Phat_(k-1)`` (the last accepted estimate, or ``Phat_0``), and the
record says so (``id_status``, ``estimate_accepted = False``).

The run ends with a :class:`~ailc_mj.loop.Status`: ``converged`` at the first trial whose
error RMS is below the tolerance; ``diverged`` when a trial's error RMS exceeds
``divergence_factor`` times the best so far, or is not finite, or the next input would not
be finite (the plant never receives it; the best input seen is kept); ``plant_failed`` when
the plant cannot run a trial; else ``max_iterations`` after trial ``iterations``.

Trial-to-trial variation: trial ``k`` starts from ``x0 + x0_std * n_k`` with ``n_k`` two
standard normals drawn from ``trial_rng(seed, k)`` before the plant draws its sensor noise
from the same generator (nothing is drawn when ``x0_std`` is zero, so noise streams do not
depend on the feature being present). With ``x0_known`` the identification is given that
drawn state (it was measured at the trial start); otherwise it estimates one per trial.

Actuator limits: when the plant reports a ``ctrlrange``, every input the loop sends (the
initial one included) is clipped to it, ``U_(k+1) = clip(Q (U_k + L e_k))``. Clipping to a
box is non-expansive, so a contracting update still contracts (towards the best
achievable input within the limits); the certificate describes the unclipped update.
``TrialRecord.saturated`` counts the samples of ``U_k`` at (or beyond) a limit.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass, replace
from typing import Literal, get_args

import numpy as np

from .._types import Array
from ..control import Certificate, LawUpdate, LearningLaw, certify
from ..identification import IdentificationOptions, TrialData, identify
from ..model import DiscreteModel
from ..plant import Measurement, PlantError
from .observers import Observer, notify
from .problem import LoopOptions, Problem
from .records import RunInfo, Solution, TrialRecord
from .status import IdOutcome, Status

Keep = Literal["all", "last"]
"""What a run keeps of its trials' arrays in memory (:class:`RunStepper`'s ``keep``)."""


def trial_rng(seed: int, k: int) -> np.random.Generator:
    """The random generator of trial ``k`` of a run seeded with ``seed``."""
    return np.random.default_rng([seed, k])


@dataclass(frozen=True, eq=False)
class _Estimate:
    """What the identification after one trial leaves the controller with."""

    outcome: IdOutcome
    iterations: int
    params: Array
    std_errors: Array
    accepted: bool


class RunStepper:
    """One AILC run advanced one trial at a time: the body of the loop, and its only copy.

    A driver (:mod:`ailc_mj.loop.drivers`) advances one stepper or many, running their trials
    together. Its part is::

        while not run.done:
            x0, rng = run.begin()
            meas = plant.run_trial(run.input, x0=x0, rng=rng)  # or run.fail(exc)
            run.record(meas)
        solution = run.finish()

    Args:
      problem: reference, nominal model family, initial estimate.
      law: the learning law (e.g. :class:`ailc_mj.control.InverseLaw`).
      options: iterations, mode, identification, stopping rules, seed, truth, ``U_0``.
      observers: receive :meth:`Observer.on_start` (here), ``on_trial`` and ``on_finish``.
      history: records of trials already run (to resume); the run continues after them
        with the next input stored in the last one.
      limits: the plant's actuator limits (its ``ctrlrange``), or None.
      keep: "all" (default): every record keeps its trial arrays; "last": when trial ``k`` is
        recorded (before its controller runs), trial ``k - 1``'s record, which the observers
        have had, is :meth:`~ailc_mj.loop.TrialRecord.released` (its arrays are in the run's
        trial files when a writer observes the run), so memory does not grow with the trials;
        the best input is kept for the solution.
    """

    def __init__(
        self,
        problem: Problem,
        law: LearningLaw,
        options: LoopOptions = LoopOptions(),
        *,
        observers: Sequence[Observer] = (),
        history: Sequence[TrialRecord] = (),
        limits: tuple[float, float] | tuple[Array, Array] | None = None,
        keep: Keep = "all",
    ) -> None:
        if keep not in get_args(Keep):
            raise ValueError(f'keep must be "all" or "last", got {keep!r}')
        self.keep = keep
        shape = problem.input_shape
        initial = options.initial_input
        u = np.zeros(shape) if initial is None else np.asarray(initial, dtype=np.float64).copy()
        if u.shape != shape:
            raise ValueError(f"initial input must have shape {shape}, got {u.shape}")
        if not np.all(np.isfinite(u)):
            raise ValueError("initial input contains non-finite values")
        self.limits = limits
        self.problem = problem
        self.law = law
        self.options = options
        self.observers = tuple(observers)
        # The certificate is for the plant as it is: the family at the truth, discretized as the
        # plant samples it (the slider: the exact ZOH model; an MJCF plant: MuJoCo's RK4 map).
        self._true_model: DiscreteModel | None = None
        if options.true_params is not None:
            self._true_model = problem.family.discretize(
                np.asarray(options.true_params), problem.dt, method=problem.plant_discretization
            )
        # the last gain built: (estimate bytes, update, certificate), reused for the same estimate
        self._prepared: tuple[bytes, LawUpdate, Certificate] | None = None
        self.info = RunInfo(problem=problem, law=law, options=options)
        notify(self.observers, "on_start", self.info)

        self.records: list[TrialRecord] = list(history)
        self._estimate = np.asarray(problem.initial_estimate, dtype=np.float64).copy()
        self._std: Array = np.full(self._estimate.shape[0], np.nan)
        self.status: Status | None = None
        self.message = ""
        # A resumed run stops where the uninterrupted one did: the stopping rules are
        # applied to the history exactly as they were when each trial was recorded.
        for i, rec in enumerate(self.records):
            if rec.k != i:
                raise ValueError(f"cannot resume: the history's record {i} is trial {rec.k}, expected trial {i}")
            if self.status is not None:
                raise ValueError(
                    f"cannot resume: trial {i} follows the end of the run ({self.status.value} at trial {i - 1})"
                )
            if i > options.iterations:
                raise ValueError(f"cannot resume: trial {i} is beyond the run's {options.iterations} learning updates")
            self.status, self.message = _stopping(self.records[:i], rec, options)
        if self.records and self.status is None:
            last = self.records[-1]
            if last.next_input is None:  # cannot happen with the rules above; a foreign history
                raise ValueError(f"cannot resume: trial {last.k} has no next input")
            u = last.next_input.copy()
        if self.records:
            self._estimate = self.records[-1].estimate.copy()
            self._std = np.asarray(self.records[-1].std_errors, dtype=float).copy()
        if limits is not None:
            u = np.clip(u, *limits)
        self._u: Array = u
        self._x0: Array = np.asarray(problem.x0, dtype=np.float64)
        self._data: list[TrialData] = []
        if options.identify_from == "all":
            self._data = [TrialData(r.u, r.y, r.x0 if options.x0_known else None) for r in self.records]
        # the trial of lowest error RMS (non-finite counts as inf; the first of the lowest) and
        # its input, kept apart from the records, which keep="last" releases
        self._best: tuple[float, int, Array] | None = None
        for i, rec in enumerate(self.records):
            self._note_best(i, rec)
        if keep == "last":
            self.records[:-1] = [r.released() for r in self.records[:-1]]

    @property
    def k(self) -> int:
        """Index of the next trial."""
        return len(self.records)

    @property
    def done(self) -> bool:
        """True when the run has stopped (a status is set, or every trial has run)."""
        return self.status is not None or self.k > self.options.iterations

    @property
    def input(self) -> Array:
        """``U_k``, the input of the next trial (N,); do not modify."""
        return self._u

    def begin(self) -> tuple[Array, np.random.Generator]:
        """Start trial ``k``: its initial state and its generator :func:`trial_rng` ``(seed, k)``.

        The random initial state (if ``x0_std`` is set) is drawn first; the plant then draws
        its sensor noise from the same generator.
        """
        rng = trial_rng(self.options.seed, self.k)
        x0 = np.asarray(self.problem.x0, dtype=np.float64)
        x0_std = np.asarray(self.problem.x0_std, dtype=np.float64)
        if np.any(x0_std > 0.0):
            x0 = x0 + x0_std * rng.standard_normal(x0.shape[0])
        self._x0 = x0
        return x0.copy(), rng

    def fail(self, exc: PlantError) -> None:
        """The plant could not run the next trial: the run ends ``plant_failed``."""
        self.status, self.message = Status.PLANT_FAILED, f"trial {self.k}: {exc}"

    def record(self, meas: Measurement, *, trial_seconds: float = 0.0) -> TrialRecord:
        """Take the measurement of trial ``k``: identify, update, certify, check the stopping rules."""
        if self.done:
            raise RuntimeError(f"the run has stopped ({self.status}); no further trial can be recorded")
        if self.keep == "last" and self.records:
            # trial k - 1 is with the observers (on disk): free its arrays before trial k's controller
            self.records[-1] = self.records[-1].released()
        u, x0 = self._u, self._x0
        t1 = time.perf_counter()
        e = self.problem.reference - meas.y
        with np.errstate(over="ignore", invalid="ignore"):  # an overflow is caught as non-finite below
            rms = float(np.sqrt(np.mean(e**2)))
        next_u: Array | None = None
        cert = Certificate(math.nan, math.nan)
        if _diverging(self.records, rms, self.options)[0]:
            # the run stops here: nothing is identified, no gain is built for a next trial
            est = _Estimate(IdOutcome.SKIPPED, 0, self._estimate, self._std, False)
        else:
            est = self._identify(u, meas.y, x0)
            next_u, cert = self._update(est.params, u, e)
        t2 = time.perf_counter()

        rec = TrialRecord(
            k=self.k,
            u=u,
            y=meas.y,
            e=e,
            position=meas.position,
            velocity=meas.velocity,
            next_input=next_u,
            rms_error=rms,
            max_error=float(np.max(np.abs(e))),
            input_peak=float(np.max(np.abs(u))),
            saturated=max(meas.saturated, _at_limits(u, self.limits)),
            estimate=est.params.copy(),
            std_errors=np.asarray(est.std_errors, dtype=float).copy(),
            id_status=est.outcome,
            id_iterations=est.iterations,
            certificate=cert,
            trial_seconds=trial_seconds,
            controller_seconds=t2 - t1,
            x0=x0.copy(),
            estimate_accepted=est.accepted,
        )
        self.records.append(rec)
        self._note_best(len(self.records) - 1, rec)
        self._estimate, self._std = est.params, est.std_errors
        notify(self.observers, "on_trial", rec)

        self.status, self.message = _stopping(self.records[:-1], rec, self.options)
        if self.status is None and next_u is not None:
            self._u = next_u
        return rec

    def _note_best(self, i: int, rec: TrialRecord) -> None:
        rms = rec.rms_error if math.isfinite(rec.rms_error) else math.inf
        if self._best is None or rms < self._best[0]:
            self._best = (rms, i, rec.u)

    def _identify(self, u: Array, y: Array, x0: Array) -> _Estimate:
        """``Phat_k`` from trial ``k`` (AILC), or the last accepted estimate kept (ILC, or a fit
        that is not usable: no information, poor fit)."""
        options, problem = self.options, self.problem
        if not options.adaptive:
            return _Estimate(IdOutcome.FIXED, 0, self._estimate, self._std, False)
        trial = TrialData(u, y, x0 if options.x0_known else None)
        self._data = [*self._data, trial] if options.identify_from == "all" else [trial]
        id_options = _with_x0(options.identification, not options.x0_known)
        if options.unique_first and not any(r.estimate_accepted and r.id_status.identified for r in self.records):
            id_options = replace(id_options, check_uniqueness=True)
        ident = identify(
            self._data,
            family=problem.family,
            dt=problem.dt,
            initial=self._estimate,
            options=id_options,
            method=problem.discretization,
            order=problem.taylor_order,
        )
        outcome = IdOutcome.of(ident.status)
        if ident.status.usable:
            return _Estimate(outcome, ident.iterations, ident.params, ident.std_errors, True)
        return _Estimate(outcome, ident.iterations, self._estimate, self._std, False)

    def _update(self, estimate: Array, u: Array, e: Array) -> tuple[Array | None, Certificate]:
        """``U_(k+1)`` (None if not finite; clipped to the limits) from the law built for
        ``Ghat(estimate)``, and that gain's certificate for the true plant (if known)."""
        key = np.asarray(estimate, dtype=float).tobytes()
        if self._prepared is not None and self._prepared[0] == key:
            # The same estimate as the last update (fixed-parameter ILC, or an estimate kept):
            # the law's gain and its certificate are pure functions of it, so reuse them.
            update, cert = self._prepared[1], self._prepared[2]
        else:
            update = self.law.prepare(self.problem.model(estimate))
            cert = Certificate(math.nan, math.nan)
            if self._true_model is not None:
                cert = certify(update, self._true_model, self.problem.samples)
            self._prepared = (key, update, cert)
        with np.errstate(all="ignore"):
            next_u: Array | None = update(u, e)
        if next_u is None or not np.all(np.isfinite(next_u)):
            return None, cert
        if self.limits is not None:
            next_u = np.clip(next_u, *self.limits)
        return next_u, cert

    def finish(self) -> Solution:
        """The :class:`Solution` of the stopped run; observers get ``on_finish``."""
        if not self.done:
            raise RuntimeError(f"the run has not stopped: trial {self.k} of {self.options.iterations} is next")
        records = self.records
        if self.status is None:
            self.status = Status.MAX_ITERATIONS
            last = records[-1].rms_error
            unit = self.options.unit
            self.message = f"ran all {self.options.iterations} learning updates; error RMS {last:.3g}{unit}"
        if not records:
            raise PlantError(self.message)
        assert self._best is not None  # there is a record
        _, best_k, best_input = self._best
        sol = Solution(
            info=self.info,
            records=records,
            status=self.status,
            message=self.message,
            best_k=best_k,
            best_input=best_input,
        )
        notify(self.observers, "on_finish", sol)
        return sol


def _diverging(previous: Sequence[TrialRecord], rms: float, options: LoopOptions) -> tuple[bool, float]:
    """Whether a trial with error RMS ``rms`` after ``previous`` diverges, and the best RMS so far."""
    best = min([r.rms_error for r in previous] + [rms])
    return not math.isfinite(rms) or (bool(previous) and rms > options.divergence_factor * best), best


def _stopping(previous: Sequence[TrialRecord], rec: TrialRecord, options: LoopOptions) -> tuple[Status | None, str]:
    """The stopping rules (module docstring) for trial ``rec`` after ``previous``: status and message.

    One function for a trial just recorded and for the history of a resumed run, so both
    stop at the same trial with the same message. (``max_iterations`` is decided by the
    trial count, in :meth:`RunStepper.finish`.)
    """
    k, rms, unit = rec.k, rec.rms_error, options.unit
    diverging, best = _diverging(previous, rms, options)
    if diverging:
        return Status.DIVERGED, (
            f"trial {k}: error RMS {rms:.3g}{unit} is not finite or exceeds {options.divergence_factor:g} x the "
            f"best ({best:.3g}{unit}); stopped, keeping the best input. Try a smaller learning gain (larger lam), "
            "AILC mode, or a better initial estimate"
        )
    if rec.next_input is None:
        return Status.DIVERGED, f"trial {k}: the next input is not finite; keeping the best input"
    if rms < options.tolerance:
        return (
            Status.CONVERGED,
            f"trial {k}: error RMS {rms:.3g}{unit} is below the tolerance {options.tolerance:g}{unit}",
        )
    return None, ""


def _at_limits(u: Array, limits: tuple[float, float] | tuple[Array, Array] | None) -> int:
    """Samples of ``u`` at or beyond the actuator limits (0 when unlimited)."""
    if limits is None:
        return 0
    at = (u <= limits[0]) | (u >= limits[1])
    return int(np.count_nonzero(at if at.ndim == 1 else np.any(at, axis=1)))


def _with_x0(opts: IdentificationOptions, estimate_x0: bool) -> IdentificationOptions:
    return opts if opts.estimate_x0 == estimate_x0 else replace(opts, estimate_x0=estimate_x0)


__all__ = ["Keep", "RunStepper", "trial_rng"]
