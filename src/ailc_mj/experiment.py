"""From a config to a run: build the plant, the problem, the law and the loop options."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .config import ConfigError, ExperimentConfig, resolve_model_path
from .identification import IdentificationOptions
from .laws import ArimotoLaw, FilteredLaw, InverseLaw, LearningLaw, NormOptimalLaw, ZeroIgnoringInverseLaw
from .loop import LoopOptions, Observer, Problem, RunStepper, Solution, TrialRecord, run_ailc
from .model import Array, SpringMassDamper
from .plant import LinearPlant, Plant
from .reference import reference


@dataclass(frozen=True, eq=False)
class Experiment:
    """Everything :func:`ailc_mj.loop.run_ailc` needs, built from one config."""

    config: ExperimentConfig
    plant: Plant
    problem: Problem
    law: LearningLaw
    options: LoopOptions
    true_params: Array
    initial_input: Array | None = None

    def run(
        self,
        observers: Sequence[Observer] = (),
        *,
        history: Sequence[TrialRecord] = (),
    ) -> Solution:
        """Run the experiment (continuing after ``history``); noise is seeded by ``trial.seed``."""
        return run_ailc(
            self.problem,
            self.law,
            self.plant,
            options=self.options,
            seed=self.config.trial.seed,
            true_params=self.true_params,
            initial_input=self.initial_input,
            observers=observers,
            history=history,
        )

    def stepper(self, observers: Sequence[Observer] = ()) -> RunStepper:
        """The run as a :class:`ailc_mj.loop.RunStepper`, for lock-step drivers (batched trials)."""
        return RunStepper(
            self.problem,
            self.law,
            options=self.options,
            seed=self.config.trial.seed,
            true_params=self.true_params,
            initial_input=self.initial_input,
            observers=observers,
            limits=self.plant.ctrlrange,
        )


def build_plant(config: ExperimentConfig) -> tuple[Plant, Array, float]:
    """The plant, its true ``(zeta, omega_n)`` and its moving mass."""
    pc, dt = config.plant, config.trial.dt
    if pc.kind == "linear":
        mass = pc.mass if pc.mass is not None else 1.0
        truth = np.array([pc.zeta if pc.zeta is not None else 0.1, pc.omega_n if pc.omega_n is not None else 0.2])
        model = SpringMassDamper(mass).discretize(truth, dt)
        return LinearPlant(model, noise_std=pc.noise_std or 0.0, limits=pc.ctrlrange), truth, mass
    from .mujoco_plant import MujocoPlant

    plant = MujocoPlant(
        resolve_model_path(config),
        dt=dt,
        joint=pc.joint,
        actuator=pc.actuator,
        sensor=pc.sensor,
        zeta=pc.zeta,
        omega_n=pc.omega_n,
        mass=pc.mass,
        noise_std=pc.noise_std,
        timestep=pc.timestep,
        integrator=pc.integrator,
        ctrlrange=pc.ctrlrange,
    )
    return plant, np.array(plant.true_params), plant.mass


def build_law(config: ExperimentConfig, family: SpringMassDamper | None = None) -> LearningLaw:
    """The law named by ``controller.law``, wrapped in the Q-filter if ``q_cutoff_hz`` is set.

    For "arimoto" without ``controller.gain`` the gain is ``(1 - lam) / h1hat`` of the initial
    model (``family`` at ``Phat0``; the plant's mass when ``family`` is None: 1 kg).
    """
    c = config.controller
    law: LearningLaw
    if c.law == "inverse":
        law = InverseLaw(lam=c.lam)
    elif c.law == "inverse-ignore-zeros":
        law = ZeroIgnoringInverseLaw(lam=c.lam)
    elif c.law == "arimoto":
        gain = c.gain
        if gain is None:
            fam = family or SpringMassDamper(c.mass or 1.0)
            h1 = fam.discretize([c.zeta0, c.omega_n0], config.trial.dt).first_markov
            gain = (1.0 - c.lam) / h1
        law = ArimotoLaw(gain=gain)
    elif c.law == "norm-optimal":
        law = NormOptimalLaw(weight_error=c.weight_error, weight_input=c.weight_input)
    else:
        raise ConfigError(f"controller.law {c.law!r} is not available")
    if c.q_cutoff_hz is not None:
        law = FilteredLaw(law, cutoff_hz=c.q_cutoff_hz, order=c.q_order, padding=c.q_padding, on=c.q_on)
    return law


def load_initial_input(config: ExperimentConfig) -> Array | None:
    """``U_0`` from ``controller.initial_input`` (a .npy file of N finite numbers), or None."""
    name = config.controller.initial_input
    if name is None:
        return None
    p = Path(name)
    if not p.is_absolute() and not p.is_file() and config.base_dir:
        p = Path(config.base_dir) / p
    if not p.is_file():
        raise ConfigError(f"initial input file {name!r} does not exist; check --input / controller.initial_input")
    try:
        u = np.load(p, allow_pickle=False)
    except (ValueError, OSError) as exc:
        raise ConfigError(
            f"initial input {name!r} is not a readable .npy array ({exc}); save it with numpy.save"
        ) from None
    n = config.trial.samples
    if u.shape != (n,):
        raise ConfigError(
            f"initial input {name!r} must have shape ({n},) (trial.duration / trial.dt samples), got {u.shape}"
        )
    if not np.issubdtype(u.dtype, np.number) or not np.all(np.isfinite(u)):
        bad = int(np.count_nonzero(~np.isfinite(u.astype(float)))) if np.issubdtype(u.dtype, np.number) else n
        raise ConfigError(
            f"initial input {name!r} has {bad} non-finite values (NaN or inf); every sample must be finite"
        )
    return u.astype(np.float64)


def build(config: ExperimentConfig) -> Experiment:
    """Build the experiment described by ``config`` (raises ConfigError or PlantConfigError)."""
    plant, truth, plant_mass = build_plant(config)
    c, t = config.controller, config.trial
    family = SpringMassDamper(c.mass if c.mass is not None else plant_mass)
    n = t.samples
    problem = Problem(
        reference=reference(t.reference, t.dt, n),
        dt=t.dt,
        family=family,
        initial_estimate=np.array([c.zeta0, c.omega_n0]),
        x0=np.array(config.plant.x0),
        x0_std=np.array(config.plant.x0_std),
        discretization=c.discretization,  # type: ignore[arg-type]
        taylor_order=c.taylor_order,
    )
    noise = c.noise_std
    if noise is None:
        noise = getattr(plant, "noise_std", None) or None
    options = LoopOptions(
        iterations=t.iterations,
        adaptive=c.mode == "ailc",
        identification=IdentificationOptions(
            zeta_bounds=c.zeta_bounds, omega_n_bounds=c.omega_n_bounds, noise_std=noise, estimate_x0=c.estimate_x0
        ),
        identify_from=c.identify_from,  # type: ignore[arg-type]
        x0_known=not c.estimate_x0,
        tolerance=t.tolerance,
        divergence_factor=t.divergence_factor,
    )
    return Experiment(
        config=config,
        plant=plant,
        problem=problem,
        law=build_law(config, family),
        options=options,
        true_params=truth,
        initial_input=load_initial_input(config),
    )


__all__ = ["Experiment", "build", "build_law", "build_plant", "load_initial_input"]
