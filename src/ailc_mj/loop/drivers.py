"""The drivers of the loop: runs advanced until they stop, their trials run together.

One driver, :func:`run_lockstep`, advances :class:`~ailc_mj.loop.RunStepper` s (the loop body,
its only copy) one trial at a time: trial ``k`` of every run still going, as one call of a
:class:`~ailc_mj.plant.TrialBatch`, then each run's identification and update (its own,
O(N)). A run that stops (converged, diverged, plant failed) drops out; the others go on.
:func:`run_ailc` is that driver on one run; :func:`run_many` gives it the runs grouped by
what their plants can batch (:class:`~ailc_mj.plant.BatchablePlant`: e.g. MuJoCo plants of
one structure share one native rollout per trial). The solutions equal those of each run
driven alone, bit for bit.
"""

from __future__ import annotations

import time
from collections.abc import Hashable, Sequence

from ..control import LearningLaw
from ..plant import BatchablePlant, Plant, PlantError, SequentialTrials, TrialBatch, TrialRequest
from .observers import Observer
from .problem import LoopOptions, Problem
from .records import Solution, TrialRecord
from .stepper import Keep, RunStepper


def run_ailc(
    problem: Problem,
    law: LearningLaw,
    plant: Plant,
    options: LoopOptions = LoopOptions(),
    *,
    observers: Sequence[Observer] = (),
    history: Sequence[TrialRecord] = (),
    keep: Keep = "all",
) -> Solution:
    """Run (or continue) adaptive ILC of ``plant`` on ``problem`` with ``law``.

    Args:
      problem: reference, nominal model family, initial estimate.
      law: the learning law (e.g. :class:`ailc_mj.control.InverseLaw`).
      plant: the real plant (anything implementing :class:`ailc_mj.plant.Plant`).
      options: iterations, mode, identification, stopping rules, seed, truth, ``U_0``
        (:class:`LoopOptions`).
      observers: receive :meth:`Observer.on_start`, ``on_trial`` and ``on_finish``.
      history: records of trials already run (to resume); the run continues after them
        with the next input stored in the last one.
      keep: "all" trials' arrays in the solution's records, or only the "last" one's (a run
        whose observers write each trial to disk: memory independent of the trial count;
        :class:`~ailc_mj.loop.RunStepper`).
    """
    check_plant_dt(plant, problem)
    run = RunStepper(problem, law, options, observers=observers, history=history, limits=plant.ctrlrange, keep=keep)
    return run_lockstep([run], SequentialTrials([plant]))[0]


def run_lockstep(runs: Sequence[RunStepper], trials: TrialBatch) -> list[Solution]:
    """Advance ``runs[i]`` on ``trials.plants[i]`` until every run has stopped.

    Returns one :class:`~ailc_mj.loop.Solution` per run, in order. ``trial_seconds`` of a
    record is its share of the (batched) trial's wall time.
    """
    if len(runs) != len(trials.plants):
        raise ValueError(f"trials must hold one plant per run ({len(runs)}), got {len(trials.plants)}")
    for run, plant in zip(runs, trials.plants, strict=True):
        check_plant_dt(plant, run.problem)
    while True:
        active = [i for i, r in enumerate(runs) if not r.done]
        if not active:
            break
        t0 = time.perf_counter()
        requests = []
        for i in active:
            x0, rng = runs[i].begin()
            requests.append(TrialRequest(index=i, u=runs[i].input, x0=x0, rng=rng))
        results = trials.run_trials(requests)
        share = (time.perf_counter() - t0) / len(active)
        for i, res in zip(active, results, strict=True):
            if isinstance(res, PlantError):
                runs[i].fail(res)
            else:
                runs[i].record(res, trial_seconds=share)
    return [r.finish() for r in runs]


def run_many(runs: Sequence[RunStepper], plants: Sequence[Plant]) -> list[Solution]:
    """Run ``runs[i]`` on ``plants[i]``; the runs whose plants batch together go in lock step.

    Plants batch when they are :class:`~ailc_mj.plant.BatchablePlant` s of one ``batch_key``
    and their runs have one trial length; every other plant runs its trials one after the
    other. Returns one solution per run, in order.
    """
    if len(runs) != len(plants):
        raise ValueError(f"plants must hold one plant per run ({len(runs)}), got {len(plants)}")
    heads: dict[Hashable, BatchablePlant] = {}
    batched: dict[Hashable, list[int]] = {}
    sequential: list[int] = []
    for i, (run, plant) in enumerate(zip(runs, plants, strict=True)):
        if isinstance(plant, BatchablePlant):
            key = (plant.batch_key, run.problem.samples)
            heads.setdefault(key, plant)
            batched.setdefault(key, []).append(i)
        else:
            sequential.append(i)
    jobs: list[tuple[list[int], TrialBatch]] = [
        (idx, heads[key].batch([plants[i] for i in idx])) for key, idx in batched.items()
    ]
    if sequential:
        jobs.append((sequential, SequentialTrials([plants[i] for i in sequential])))
    solutions: list[Solution | None] = [None] * len(runs)
    for idx, trials in jobs:
        for i, sol in zip(idx, run_lockstep([runs[i] for i in idx], trials), strict=True):
            solutions[i] = sol
    return [s for s in solutions if s is not None]


def check_plant_dt(plant: Plant, problem: Problem) -> None:
    """Raise ValueError when the plant's control period is not the problem's."""
    if abs(plant.dt - problem.dt) > 1e-12 * problem.dt:
        raise ValueError(f"plant dt {plant.dt} s differs from the problem's dt {problem.dt} s")


__all__ = ["check_plant_dt", "run_ailc", "run_lockstep", "run_many"]
