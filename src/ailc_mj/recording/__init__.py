"""Rerun recordings (the only ``rerun`` imports are in this subpackage).

- :mod:`~ailc_mj.recording.run`: :class:`Recorder`, a run's recording (what is in the file: its docstring);
- :mod:`~ailc_mj.recording.sweep`: :func:`record_sweep`, a sweep's;
- :mod:`~ailc_mj.recording.scene` (the plant in 3D), :mod:`~ailc_mj.recording.blueprint` (the
  layout), :mod:`~ailc_mj.recording.text` (the log and the notes), :mod:`~ailc_mj.recording.chunks`
  (entities, colours, the file written atomically).
"""

from typing import TYPE_CHECKING

from .._lazy import lazy

if TYPE_CHECKING:
    from .blueprint import default_blueprint as default_blueprint
    from .chunks import APPLICATION_ID as APPLICATION_ID
    from .chunks import PARAMS as PARAMS
    from .chunks import TABS as TABS
    from .chunks import TRIAL_SIGNALS as TRIAL_SIGNALS
    from .chunks import iteration_color as iteration_color
    from .chunks import log10_or_none as log10_or_none
    from .chunks import smoothed_input as smoothed_input
    from .chunks import trial_entity as trial_entity
    from .run import Recorder as Recorder
    from .scene import Kinematics as Kinematics
    from .sweep import record_sweep as record_sweep

# Loaded on first use (PEP 562): a sweep's finish needs record_sweep, not the run's Recorder
# (which loads the laws and their certificate: ~0.2 s of the sweep's main process).
_WHERE = {
    "default_blueprint": "blueprint",
    "APPLICATION_ID": "chunks",
    "PARAMS": "chunks",
    "TABS": "chunks",
    "TRIAL_SIGNALS": "chunks",
    "iteration_color": "chunks",
    "log10_or_none": "chunks",
    "smoothed_input": "chunks",
    "trial_entity": "chunks",
    "Recorder": "run",
    "Kinematics": "scene",
    "record_sweep": "sweep",
}
__getattr__, __dir__ = lazy(__name__, _WHERE, globals())

__all__ = [
    "APPLICATION_ID",
    "PARAMS",
    "TABS",
    "TRIAL_SIGNALS",
    "Kinematics",
    "Recorder",
    "default_blueprint",
    "iteration_color",
    "log10_or_none",
    "record_sweep",
    "smoothed_input",
    "trial_entity",
]
