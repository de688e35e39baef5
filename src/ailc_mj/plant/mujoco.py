"""The MuJoCo plant: any MJCF model that is linear about an operating point, one trial per
native rollout.

Only :mod:`ailc_mj.plant` imports ``mujoco``.

Two ways to build it:

- **The slider** (``joint``, ``actuator``, ``sensor``: the default, the paper's plant): one
  slide joint on a spring and damper, one motor, one ``jointpos`` sensor. The slide joint's
  ``stiffness`` k and ``damping`` c and the moving mass m (the subtree mass of the joint's
  body plus the joint armature) give ``zeta = c / (2 sqrt(k m))`` and ``omega_n = sqrt(k / m)``
  (``true_params``); ``zeta``, ``omega_n``, ``mass`` override them. Anything the linear
  slider does not have (a polynomial stiffness, friction, limits, contacts, gravity along the
  axis, actuator dynamics or bias, a second degree of freedom, ...) is refused at load with one
  line naming the attribute (:func:`~ailc_mj.plant.mujoco_checks.nonlinear_features`).
- **Any linear model** (``actuators``, ``sensors``: lists of names; ``keyframe``): the inputs
  are the listed actuators' controls, the outputs the listed sensors' readings (``"name"``
  for all of a sensor's components, ``"name[k]"`` for one). The operating point is the
  keyframe's ``qpos`` (or ``qpos0``), at rest, zero control; the state is the deviation
  ``x = (dq, v)`` (2 nv numbers, ``x0``), the outputs are deviations from their reading at the
  operating point, ``y - y0``. The model is refused, one line each, for a feature named in
  :func:`~ailc_mj.plant.mujoco_checks.unmodelled_features`, for dynamics or a sensor the
  random probe finds not linear in the box ``probe_box``, for an operating point that is not
  an equilibrium, and for a sensor with feedthrough (:mod:`ailc_mj.plant.mujoco_linear`). The
  truth of named unknowns is read from the model (:meth:`MujocoPlant.truth`) and ``overrides``
  change it; the nominal model family comes from :func:`ailc_mj.plant.mujoco_family.mechanical_family`.

Both: a trial holds ``u(i)`` over each control period ``dt`` (a whole number of MJCF
timesteps: the plant substeps) and runs as native ``mujoco.rollout.rollout`` calls of about
``chunk_steps`` steps each (:mod:`~ailc_mj.plant.mujoco_rollout`: bit for bit one call, in
memory independent of N x substeps); the output is
the sensors at the end of each period, ``Y = [y(1) .. y(N)]`` (:mod:`ailc_mj._types`), plus
white Gaussian noise of each sensor's ``noise`` standard deviation (MuJoCo stores that
attribute but does not apply it) or of ``noise_std``. One actuator and one output (SISO):
``U`` and ``Y`` are (N,); otherwise ``U`` is (N, m) and ``Y`` (N, p).

The integrator defaults to RK4 whatever the file says: at the control period it samples the
slider like the exact ZOH model (to ~1e-13), and the nominal family's ``"rk4"``
discretization is MuJoCo's RK4 map itself for any model, while MuJoCo's semi-implicit Euler
would add a plant-model mismatch (2e-4 relative on the slider, and it moves the discrete zero
from about -1 to 0). Choose ``integrator = "Euler"`` (or ``"file"``) to study that mismatch on
purpose.

MuJoCo's own warnings ("Nan, Inf or huge value in QACC ...") are captured while a rollout
runs (:mod:`ailc_mj.plant.warnings`) and become the message of the :class:`PlantError`, hence
the run's status message: nothing is printed on stderr and no ``MUJOCO_LOG.TXT`` is written.
"""

from __future__ import annotations

import copy
import threading
import warnings
from collections import OrderedDict
from collections.abc import Sequence
from pathlib import Path

import mujoco
import mujoco.rollout
import numpy as np
from numpy.typing import NDArray

from .._types import Array
from .._warning import MujocoCompileWarning
from ..config.paths import mjcf_names_other_files
from .base import Measurement, Plant, PlantConfigError
from .mujoco_batch import MujocoPlantBatch
from .mujoco_checks import can_collide, nonlinear_features
from .mujoco_linear import DEFAULT_BOX, BoxWidth, LinearityReport
from .mujoco_rollout import RolloutPieces, rollout_periods
from .mujoco_scene import BodyPoses, Scene, body_poses_of, scene_of
from .mujoco_setup import INTEGRATORS, MujocoSetup
from .warnings import BAD_WARNINGS, captured_warnings

_PARSED: OrderedDict[tuple[str, bytes], tuple[mujoco.MjModel, tuple[str, ...]]] = OrderedDict()
_PARSED_LOCK = threading.Lock()  # a Dask worker may run tasks in threads
PARSED_MODELS = 8
"""How many parsed MJCF files a process keeps (each is copied for every plant built from it)."""


def load_mjcf(path: Path) -> mujoco.MjModel:
    """The compiled model of the MJCF file ``path``: a fresh ``MjModel`` the caller may change.

    A sweep builds one plant per run from the same file: parsing it costs ~0.5-0.8 ms, a copy
    of the compiled model ~0.16 ms (the slider, measured). So a file is parsed once per process
    and copied for each plant (``mj_copyModel``: the same model, bit for bit), keyed by its
    resolved path and its whole text, so an edited file is parsed again. A file that names
    other files (``file=``: includes, meshes) is parsed every time, since they may change alone.

    The compiler's warnings are captured (MuJoCo would print them and append them to
    ``MUJOCO_LOG.TXT`` in the working directory) and issued as :class:`MujocoCompileWarning`,
    one line each, at every load (Python shows a warning once per process by default).
    """
    model, texts = _load(path)
    _warn(texts)
    return model


def _load(path: Path) -> tuple[mujoco.MjModel, tuple[str, ...]]:
    """:func:`load_mjcf`'s model (a fresh copy) and the compiler's warnings, one line each."""
    try:
        data = path.read_bytes()
    except OSError:  # unreadable: MuJoCo's own error names the problem, as before
        data = None
    if data is None or mjcf_names_other_files(data):
        return _parse(path)
    key = (str(path.resolve()), data)
    with _PARSED_LOCK:
        hit = _PARSED.get(key)
        if hit is not None:
            _PARSED.move_to_end(key)
    if hit is None:
        hit = _parse(path)  # ValueError: the caller names the file
        with _PARSED_LOCK:
            _PARSED[key] = hit
            if len(_PARSED) > PARSED_MODELS:
                _PARSED.popitem(last=False)
    return copy.copy(hit[0]), hit[1]


def _parse(path: Path) -> tuple[mujoco.MjModel, tuple[str, ...]]:
    """The compiled model and the compiler's warnings, each on one line naming the file."""
    with captured_warnings() as texts:
        model = mujoco.MjModel.from_xml_path(str(path))
    lines = ("; ".join(line.strip() for line in t.splitlines() if line.strip()) for t in texts)
    return model, tuple(f"MuJoCo compiling {str(path)!r}: {line}" for line in lines)


def _warn(texts: tuple[str, ...]) -> None:
    for text in texts:
        warnings.warn(text, MujocoCompileWarning, stacklevel=3)


class MujocoPlant(MujocoSetup, RolloutPieces):
    """An MJCF model run as the real plant (implements ``Plant`` and ``BatchablePlant``).

    Args:
      path: MJCF file.
      dt: control period, s; a whole multiple of the (possibly overridden) timestep.
      joint, actuator, sensor: the slider's slide joint, motor and jointpos sensor (defaults
        "slider", "motor", "position"; not with ``actuators``/``sensors``).
      zeta, omega_n: the slider's overrides of the file's truth (change k and c, keep m).
      mass: the slider's override of the moving mass, kg (applied to the joint's body).
      actuators, sensors: the general plant's inputs and outputs, by name (see the module
        docstring); both or neither.
      keyframe: the general plant's operating point (a ``<key>`` name); None: ``qpos0``.
      overrides: the general plant's changes to the truth, ``(element, attribute, value)``
        as for an :class:`~ailc_mj.plant.unknowns.Unknown` (``("tendon:shaft", "stiffness", 4.0)``).
      probe_box: half-widths ``(dq, v, u)`` of the general plant's linearity probe (scalars or
        per coordinate: nv, nv, m), in the units of the joints and controls; choose them from
        the run (the reference's range with a margin, the input bound).
      noise_std: sensor noise standard deviation(s), in the sensors' units: one value for all
        outputs, or one per entry of ``sensors``; None keeps each sensor's MJCF ``noise``.
      timestep: override of the MJCF timestep, s.
      integrator: "RK4" (default), "Euler", "implicit", "implicitfast", or "file".
      ctrlrange: override of the actuators' limits (lo, hi) (None keeps the file's).
    """

    def __init__(
        self,
        path: str | Path,
        *,
        dt: float,
        joint: str | None = None,
        actuator: str | None = None,
        sensor: str | None = None,
        zeta: float | None = None,
        omega_n: float | None = None,
        mass: float | None = None,
        actuators: Sequence[str] | None = None,
        sensors: Sequence[str] | None = None,
        keyframe: str | None = None,
        overrides: Sequence[tuple[str, str, float]] = (),
        probe_box: Sequence[float | Sequence[float]] = DEFAULT_BOX,
        noise_std: float | Sequence[float] | None = None,
        timestep: float | None = None,
        integrator: str = "RK4",
        ctrlrange: tuple[float, float] | None = None,
    ) -> None:
        path = Path(path)
        if not path.is_file():
            raise PlantConfigError(f"MJCF file {str(path)!r} does not exist; check plant.model")
        try:
            model, texts = _load(path)
        except ValueError as exc:
            first = str(exc).strip().splitlines()[0] if str(exc).strip() else "parse error"
            raise PlantConfigError(f"cannot load MJCF {str(path)!r}: {first}") from None
        _warn(texts)
        self.compile_warnings = texts
        """MuJoCo's compiler warnings on the MJCF (issued as :class:`MujocoCompileWarning` too)."""
        self._path = path
        self._model = model
        self._general = actuators is not None or sensors is not None
        if self._general:
            slider_args: dict[str, str | float | None] = {"joint": joint, "actuator": actuator, "sensor": sensor}
            slider_args |= {"zeta": zeta, "omega_n": omega_n, "mass": mass}
            given = [k for k, v in slider_args.items() if v is not None]
            if given:
                raise PlantConfigError(
                    f"{', '.join(given)} belong to the slider plant; with actuators and sensors, name the truth's "
                    "changes in overrides"
                )
            if actuators is None or sensors is None:
                missing = "actuators" if actuators is None else "sensors"
                raise PlantConfigError(
                    f"{missing} must be given with {'sensors' if missing == 'actuators' else 'actuators'}"
                )
        else:
            if keyframe is not None or tuple(overrides):
                raise PlantConfigError("keyframe and overrides need the general plant (actuators and sensors)")
        self._set_timing(dt, timestep, integrator)
        if self._general:
            self._init_general(list(actuators or ()), list(sensors or ()), keyframe, overrides, probe_box)
        else:
            self._init_slider(joint or "slider", actuator or "motor", sensor or "position", zeta, omega_n, mass)
        self._init_limits_and_noise(ctrlrange, noise_std)
        if not self._general:
            problems = nonlinear_features(model, self._joint, self._actuators[0], self._body)
            if problems:
                more = f" (and {len(problems) - 1} more)" if len(problems) > 1 else ""
                raise PlantConfigError(f"{path.name} is not the linear slider the model assumes: {problems[0]}{more}")
        if not can_collide(model):
            # No geom pair passes the contype/conaffinity filter and there are no explicit
            # pairs or flexes: collision detection can never find a contact, so skipping it
            # changes nothing but the cost (about a fifth of an RK4 step of the slider).
            model.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_CONTACT
        if self._general:
            self._check_linear()
        self._data = mujoco.MjData(model)
        self._spec = mujoco.mjtState.mjSTATE_FULLPHYSICS

    @property
    def noise_std(self) -> float | Array:
        """The sensor noise standard deviation: a float for one output, else one per output (p,)."""
        return float(self._noise[0]) if self._noise.size == 1 else self._noise.copy()

    @property
    def substeps(self) -> int:
        return self._substeps

    @property
    def timestep(self) -> float:
        """The MJCF timestep (after the override), s: ``dt / substeps``."""
        return float(self._model.opt.timestep)

    @property
    def integrator(self) -> str:
        value = int(self._model.opt.integrator)
        return next(name for name, enum in INTEGRATORS.items() if int(enum) == value)

    # --- inputs, outputs, operating point ----------------------------------------------------
    @property
    def n_inputs(self) -> int:
        """m, the number of actuators driven."""
        return len(self._actuators)

    @property
    def n_outputs(self) -> int:
        """p, the number of output rows (sensor components)."""
        return int(self._rows.size)

    @property
    def nv(self) -> int:
        """Degrees of freedom (the state has 2 nv numbers)."""
        return int(self._model.nv)

    @property
    def actuator_ids(self) -> tuple[int, ...]:
        """MjModel ids of the actuators driven, in input order."""
        return self._actuators

    @property
    def sensor_rows(self) -> NDArray[np.int_]:
        """Indices into ``sensordata`` of the outputs (p,), in output order."""
        return self._rows.copy()

    @property
    def output_names(self) -> tuple[str, ...]:
        """One name per output row (``"name"``, or ``"name[k]"`` for a component)."""
        return self._output_names

    @property
    def qpos_op(self) -> Array:
        """The operating point's ``qpos`` (nq,)."""
        return self._qpos_op.copy()

    @property
    def y0(self) -> Array:
        """The outputs' reading at the operating point (p,); the plant returns ``y - y0``."""
        return self._y0.copy()

    @property
    def keyframe(self) -> str | None:
        return self._keyframe

    @property
    def probe_box(self) -> tuple[BoxWidth, ...]:
        """The half-widths ``(dq, v, u)`` of the linearity probe (and the linearization's steps)."""
        return self._probe_box

    @property
    def linearity(self) -> LinearityReport | None:
        """The general plant's linearity probe at load (None for the slider)."""
        return self._report

    # --- Plant protocol ----------------------------------------------------------------
    @property
    def dt(self) -> float:
        return self._dt

    def run_trial(self, u: Array, *, x0: Array, rng: np.random.Generator) -> Measurement:
        """One trial: ``u`` (N,) or (N, m) held over each period, from ``x0`` (2 nv,)."""
        u = self.checked_input(u)
        d = self._data
        state0 = self.initial_state(x0)  # resets d
        with captured_warnings() as texts:
            state, sensordata, _ = rollout_periods([self], [d], state0[None], [u], chunk_steps=self.chunk_steps)
        bad = [w for w in BAD_WARNINGS if d.warning[w].number > 0]
        return self.measure(u, state[0], sensordata[0], rng, bad, texts)

    # --- batching (BatchablePlant), and the pieces of a trial a batch shares ---------------
    @property
    def structure(self) -> tuple[int, ...]:
        """What plants must share to run in one batched rollout: sizes and substeps."""
        m = self._model
        return (m.nq, m.nv, m.nu, m.na, m.nsensordata, mujoco.mj_stateSize(m, self._spec), self._substeps)

    @property
    def batch_key(self) -> tuple[object, ...]:
        """Plants of one structure and control period run their trials in one rollout."""
        return (type(self).__name__, *self.structure, self._dt)

    def batch(self, plants: Sequence[Plant]) -> MujocoPlantBatch:
        """One batched rollout per trial of ``plants`` (:class:`MujocoPlantBatch`)."""
        mine = [p for p in plants if isinstance(p, MujocoPlant)]
        if len(mine) != len(plants):
            raise TypeError("a MujocoPlant batches with MujocoPlants only (BatchablePlant.batch_key tells them apart)")
        return MujocoPlantBatch(mine)

    @property
    def mj_model(self) -> mujoco.MjModel:
        """The compiled model (with the overrides), for a batched rollout; do not modify it."""
        return self._model

    # --- the model in 3D, for viewers ------------------------------------------------------
    def scene(self) -> Scene:
        """Every body, geom and site of the model, for drawing (shapes in body frames)."""
        return scene_of(self._model)

    def body_poses(self, positions: Array) -> BodyPoses:
        """World poses of all bodies and sites at each row of ``positions`` (frames x nq):
        MuJoCo's ``qpos`` (absolute joint positions, in the order of ``scene().joints``; the
        slider: its position, m); the plant's own state is untouched."""
        return body_poses_of(self._model, positions)

    def trial_positions(self, x0: Array, position: Array) -> Array:
        """MuJoCo's ``qpos`` over a trial, (N+1, nq): the initial state's (:meth:`qpos_at` of
        ``x0``, t = 0) then a :class:`Measurement`'s ``position`` (N,) or (N, nq) at t = i dt;
        what :meth:`body_poses` takes to draw the whole mechanism over the trial."""
        q = np.asarray(position, dtype=np.float64)
        nq = self._model.nq
        if q.ndim == 1 and nq == 1:
            q = q[:, None]
        if q.ndim != 2 or q.shape[1] != nq:
            raise ValueError(f"position must have shape (N, {nq}) (or (N,) for one coordinate), got {q.shape}")
        return np.concatenate([self.qpos_at(x0)[None], q])


__all__ = ["INTEGRATORS", "MujocoPlant", "PlantConfigError", "load_mjcf"]
