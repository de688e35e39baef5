"""The real plant behind a small protocol (a trial: input sequence in, measured output out).

- :mod:`~ailc_mj.plant.base`: the :class:`Plant` protocol, :class:`Measurement`, trial batches;
- :mod:`~ailc_mj.plant.linear`: the exact linear model as a plant (SISO or MIMO);
- :mod:`~ailc_mj.plant.mujoco`: the MuJoCo plant of an MJCF file (the only ``mujoco`` imports
  are in this subpackage): the slider, or any linear model with actuators and sensors by
  name; its construction (:mod:`~ailc_mj.plant.mujoco_setup`), its checks
  (:mod:`~ailc_mj.plant.mujoco_checks`), its linearization and linearity probe
  (:mod:`~ailc_mj.plant.mujoco_linear`), a trial's pieces and the rollout in chunks
  (:mod:`~ailc_mj.plant.mujoco_rollout`), batched rollouts (:mod:`~ailc_mj.plant.mujoco_batch`),
  3D scene (:mod:`~ailc_mj.plant.mujoco_scene`) and captured warnings
  (:mod:`~ailc_mj.plant.warnings`);
- :mod:`~ailc_mj.plant.unknowns`: unknowns named by MJCF element and attribute (pure);
  :mod:`~ailc_mj.plant.mujoco_unknowns` resolves, reads and writes them on a compiled model;
  :mod:`~ailc_mj.plant.mujoco_family`: the affine mechanical model family from MuJoCo;
- :mod:`~ailc_mj.plant.mujoco_load`: the integration's entry point, from an MJCF and names to
  the plant, its model family, the true parameters and their names::

      plant_and_family(
          path: str | Path,                      # the MJCF
          *,
          dt: float,                             # control period, s (a multiple of the timestep)
          actuators: Sequence[str],              # inputs, by actuator name (m)
          sensors: Sequence[str],                # outputs, by sensor name, "name[k]" for one component (p)
          unknowns: Sequence[Unknown | Mapping], # what is identified; a mapping has the keys
                                                 # element, attribute, bounds, initial, scale, name
          keyframe: str | None = None,           # the operating point (None: qpos0)
          parameterization: Parameterization | str | None = None,  # None / "mjcf": P = a;
                                                 # "slider": P = (zeta, omega_n); or an object
          names: Sequence[str] | None = None,    # P's names (required with an object)
          noise_std=None, timestep=None, integrator="RK4", ctrlrange=None,
          overrides=(), probe_box=DEFAULT_BOX,   # as for MujocoPlant
      ) -> PlantAndFamily                        # NamedTuple (plant, family, truth (np,), names (np))

  Every refusal (a missing element or attribute, bounds that exclude the initial estimate, a
  sensor not linear in the state, a nonlinear feature, a non-affine unknown) is one line,
  :class:`PlantConfigError` (a ``ValueError``), naming it.

The MuJoCo modules are not imported here: ``from ailc_mj.plant import Plant`` does not load
MuJoCo; ``plant_and_family`` and ``PlantAndFamily`` are loaded (with MuJoCo) on first use.
"""

from typing import Any

from .._warning import MujocoCompileWarning as MujocoCompileWarning
from .base import BatchablePlant as BatchablePlant
from .base import Measurement as Measurement
from .base import Plant as Plant
from .base import PlantConfigError as PlantConfigError
from .base import PlantError as PlantError
from .base import SequentialTrials as SequentialTrials
from .base import TrialBatch as TrialBatch
from .base import TrialRequest as TrialRequest
from .linear import LinearPlant as LinearPlant

_LAZY = {"plant_and_family", "PlantAndFamily"}


def __getattr__(name: str) -> Any:
    """``plant_and_family`` and ``PlantAndFamily`` from :mod:`~ailc_mj.plant.mujoco_load`,
    imported (with MuJoCo) on first use."""
    if name in _LAZY:
        from . import mujoco_load

        return getattr(mujoco_load, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


__all__ = [
    "BatchablePlant",
    "LinearPlant",
    "Measurement",
    "MujocoCompileWarning",
    "Plant",
    "PlantAndFamily",
    "PlantConfigError",
    "PlantError",
    "SequentialTrials",
    "TrialBatch",
    "TrialRequest",
    "plant_and_family",
]
