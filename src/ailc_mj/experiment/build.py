"""From a config to a run: the plant, the problem, the law and the loop's options, built and checked."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import cast

import numpy as np

from .._choices import ReferenceName
from .._types import Array
from ..config import ConfigError, ExperimentConfig, check_noise
from ..control import LearningLaw
from ..identification import IdentificationOptions
from ..loop import Keep, LoopOptions, Observer, Problem, RunStepper, Solution, TrialRecord, run_ailc
from ..model import SpringMassDamper
from ..model.reference import reference
from ..plant import Plant
from .general import build_general
from .inputs import load_initial_input
from .laws import checked_general_law, checked_law
from .plant import build_plant, check_model


@dataclass(frozen=True, eq=False)
class Experiment:
    """Everything :func:`ailc_mj.loop.run_ailc` needs, built from one config."""

    config: ExperimentConfig
    plant: Plant
    problem: Problem
    law: LearningLaw
    options: LoopOptions

    @property
    def true_params(self) -> Array:
        """The plant's truth (from its MJCF and the config's overrides)."""
        assert self.options.true_params is not None  # build() always sets it
        return self.options.true_params

    @property
    def initial_input(self) -> Array | None:
        """``U_0`` as loaded from ``controller.initial_input`` (None: zeros)."""
        return self.options.initial_input

    def run(
        self, observers: Sequence[Observer] = (), *, history: Sequence[TrialRecord] = (), keep: Keep = "all"
    ) -> Solution:
        """Run the experiment (continuing after ``history``); noise is seeded by ``trial.seed``;
        ``keep``: every trial's arrays in the solution, or the "last" one's (:func:`~ailc_mj.loop.run_ailc`)."""
        return run_ailc(
            self.problem, self.law, self.plant, self.options, observers=observers, history=history, keep=keep
        )

    def stepper(self, observers: Sequence[Observer] = ()) -> RunStepper:
        """The run as a :class:`ailc_mj.loop.RunStepper`, for lock-step drivers (batched trials)."""
        return RunStepper(self.problem, self.law, self.options, observers=observers, limits=self.plant.ctrlrange)


def build(config: ExperimentConfig) -> Experiment:
    """Build the experiment described by ``config`` (raises ConfigError or PlantConfigError).

    ``controller.parameterization = "mjcf"``: the general path (:mod:`~ailc_mj.experiment.general`);
    "slider": the paper's plant and its (zeta, omega_n), as below.
    """
    if config.controller.parameterization == "mjcf":
        if config.controller.estimate_x0:
            raise ConfigError(
                'controller.estimate_x0 is the slider\'s; with "mjcf" every trial starts at rest (x0 known)'
            )
        gplant, problem, options, _ = build_general(config)
        law = checked_general_law(config, problem)
        return Experiment(config=config, plant=gplant, problem=problem, law=law, options=options)
    plant, truth, plant_mass = build_plant(config)
    c, t = config.controller, config.trial
    family = SpringMassDamper(c.mass if c.mass is not None else plant_mass)
    n = t.samples
    # The controller's models: the initial estimate, and the corners of the box the
    # identification searches (a run must be able to discretize wherever it may go).
    method, order = c.method, c.taylor_order
    check_model(
        family, (c.zeta0, c.omega_n0), t.dt, what="controller.zeta0, omega_n0, mass", method=method, order=order
    )
    if c.mode == "ailc":
        for z in c.zeta_bounds:
            for w in c.omega_n_bounds:
                what = "a corner of controller.zeta_bounds x omega_n_bounds"
                check_model(family, (z, w), t.dt, what=what, method=method, order=order)
    problem = Problem(
        # the slider names one of REFERENCES; any other name (or a list) is refused by reference() itself
        reference=reference(cast(ReferenceName, t.reference), t.dt, n),
        dt=t.dt,
        family=family,
        initial_estimate=np.array([c.zeta0, c.omega_n0]),
        x0=np.array(config.plant.x0),
        x0_std=np.array(config.plant.x0_std),
        discretization=c.method,
        taylor_order=c.taylor_order,
    )
    noise = c.noise_std
    if noise is None:
        noise = getattr(plant, "noise_std", None) or None
        check_noise("the MJCF sensor's noise (plant.noise_std)", noise)
    options = LoopOptions(
        iterations=t.iterations,
        adaptive=c.mode == "ailc",
        identification=IdentificationOptions(
            zeta_bounds=c.zeta_bounds, omega_n_bounds=c.omega_n_bounds, noise_std=noise, estimate_x0=c.estimate_x0
        ),
        identify_from=c.identify_from,
        x0_known=not c.estimate_x0,
        tolerance=t.tolerance,
        divergence_factor=t.divergence_factor,
        seed=t.seed,
        true_params=truth,
        initial_input=load_initial_input(config),
    )
    return Experiment(config=config, plant=plant, problem=problem, law=checked_law(config, family), options=options)


__all__ = ["Experiment", "build"]
