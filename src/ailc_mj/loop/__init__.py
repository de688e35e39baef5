"""The AILC loop: trial, identify, rebuild the gain, update the input; repeat.

- :mod:`~ailc_mj.loop.problem`: the :class:`Problem` and the :class:`LoopOptions` of a run;
- :mod:`~ailc_mj.loop.records`: a :class:`TrialRecord` per trial, the :class:`Solution`;
- :mod:`~ailc_mj.loop.status`: how a run ended (:class:`Status`), what each identification did
  (:class:`IdOutcome`), with messages;
- :mod:`~ailc_mj.loop.stepper`: :class:`RunStepper`, the loop's body, one trial at a time;
- :mod:`~ailc_mj.loop.drivers`: :func:`run_ailc` and the lock-step driver of many runs;
- :mod:`~ailc_mj.loop.observers`: side effects reach a run through observers.
"""

from typing import TYPE_CHECKING

from .._lazy import lazy

if TYPE_CHECKING:
    from .drivers import check_plant_dt as check_plant_dt
    from .drivers import run_ailc as run_ailc
    from .drivers import run_lockstep as run_lockstep
    from .drivers import run_many as run_many
    from .observers import DeferredStart as DeferredStart
    from .observers import Observer as Observer
    from .problem import LoopOptions as LoopOptions
    from .problem import Problem as Problem
    from .records import RunInfo as RunInfo
    from .records import Solution as Solution
    from .records import TrialRecord as TrialRecord
    from .status import IdOutcome as IdOutcome
    from .status import Status as Status
    from .stepper import Keep as Keep
    from .stepper import RunStepper as RunStepper
    from .stepper import trial_rng as trial_rng

# Loaded on first use (PEP 562): a sweep's main process needs the enums of `status` for its
# summary, not the run machinery of the drivers (control, identification, scipy: ~0.3 s).
_WHERE = {
    "check_plant_dt": "drivers",
    "run_ailc": "drivers",
    "run_lockstep": "drivers",
    "run_many": "drivers",
    "DeferredStart": "observers",
    "Observer": "observers",
    "LoopOptions": "problem",
    "Problem": "problem",
    "RunInfo": "records",
    "Solution": "records",
    "TrialRecord": "records",
    "IdOutcome": "status",
    "Status": "status",
    "Keep": "stepper",
    "RunStepper": "stepper",
    "trial_rng": "stepper",
}
__getattr__, __dir__ = lazy(__name__, _WHERE, globals())

__all__ = [
    "DeferredStart",
    "IdOutcome",
    "Keep",
    "LoopOptions",
    "Observer",
    "Problem",
    "RunInfo",
    "RunStepper",
    "Solution",
    "Status",
    "TrialRecord",
    "check_plant_dt",
    "run_ailc",
    "run_lockstep",
    "run_many",
    "trial_rng",
]
