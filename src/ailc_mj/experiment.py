"""From a config to a run: build the plant, the problem, the law and the loop options."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from .config import ConfigError, ExperimentConfig, resolve_model_path
from .identification import IdentificationOptions
from .laws import InverseLaw, LearningLaw
from .loop import LoopOptions, Observer, Problem, Solution, TrialRecord, run_ailc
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
            observers=observers,
            history=history,
        )


def build_plant(config: ExperimentConfig) -> tuple[Plant, Array, float]:
    """The plant, its true ``(zeta, omega_n)`` and its moving mass."""
    pc, dt = config.plant, config.trial.dt
    if pc.kind == "linear":
        mass = pc.mass if pc.mass is not None else 1.0
        truth = np.array([pc.zeta if pc.zeta is not None else 0.1, pc.omega_n if pc.omega_n is not None else 0.2])
        model = SpringMassDamper(mass).discretize(truth, dt)
        return LinearPlant(model, noise_std=pc.noise_std or 0.0), truth, mass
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
    )
    return plant, np.array(plant.true_params), plant.mass


def build_law(config: ExperimentConfig) -> LearningLaw:
    c = config.controller
    if c.law == "inverse":
        return InverseLaw(lam=c.lam)
    raise ConfigError(f"controller.law {c.law!r} is not available")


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
        config=config, plant=plant, problem=problem, law=build_law(config), options=options, true_params=truth
    )


__all__ = ["Experiment", "build", "build_law", "build_plant"]
