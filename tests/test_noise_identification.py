"""Sensor noise, random initial states, identify_from = "all" and honest standard errors."""

from __future__ import annotations

import numpy as np
import pytest

from ailc_mj.identification import IdentificationOptions
from ailc_mj.laws import InverseLaw
from ailc_mj.loop import LoopOptions, Problem, run_ailc, trial_rng
from ailc_mj.model import SpringMassDamper
from ailc_mj.plant import LinearPlant
from ailc_mj.reference import reference

TRUTH = np.array([0.1, 0.2])
DT, N = 0.05, 200  # 10 s on a coarse grid keeps 50 runs fast
SIGMA = 1e-3


def _run(seed: int, *, x0_std: tuple[float, float] = (0.0, 0.0), x0_known: bool = True, iterations: int = 3):
    family = SpringMassDamper(1.0)
    plant = LinearPlant(family.discretize(TRUTH, DT), noise_std=SIGMA)
    problem = Problem(
        reference=reference("paper-soft", DT, N),
        dt=DT,
        family=family,
        initial_estimate=np.array([5.0, 5.0]),
        x0_std=np.array(x0_std),
    )
    options = LoopOptions(
        iterations=iterations,
        identification=IdentificationOptions(noise_std=SIGMA),
        identify_from="all",
        x0_known=x0_known,
        tolerance=0.0,
    )
    return run_ailc(problem, InverseLaw(0.5), plant, options=options, seed=seed, true_params=TRUTH)


def test_standard_errors_are_honest_over_50_seeds() -> None:
    """Across 50 seeds the truth lies within 2 standard errors in >= 90 % of the runs.

    For a correct, Gaussian, asymptotically efficient estimate the expected coverage of
    +-2 SE is 95.4 % per parameter; 90 % leaves room for the binomial spread of 50 runs
    (one standard deviation is 3 %).
    """
    inside = []
    for seed in range(50):
        rec = _run(seed).records[-1]
        assert np.all(np.isfinite(rec.std_errors)) and np.all(rec.std_errors > 0)
        inside.append(np.abs(rec.estimate - TRUTH) <= 2.0 * rec.std_errors)
    inside = np.array(inside)
    per_param = inside.mean(axis=0)
    assert np.all(per_param >= 0.90), per_param
    assert inside.all(axis=1).mean() >= 0.85  # both at once: about 0.954^2 = 0.91 expected


def test_all_trials_shrink_the_standard_errors() -> None:
    sol = _run(7, iterations=4)
    se = np.array([r.std_errors for r in sol.records])
    # trial 0 (U = 0, x0 = 0) carries no information; from then on every trial adds data
    assert np.all(np.isnan(se[0]))
    assert np.all(np.diff(se[1:], axis=0) < 0)


def test_random_initial_state_is_drawn_from_the_trial_generator() -> None:
    std = (1e-2, 5e-3)
    sol = _run(11, x0_std=std)
    for r in sol.records:
        expected = np.array(std) * trial_rng(11, r.k).standard_normal(2)
        np.testing.assert_array_equal(r.x0, expected)
    assert len({tuple(r.x0) for r in sol.records}) == len(sol.records)
    # the same seed gives the same states and measurements: bit for bit
    again = _run(11, x0_std=std)
    np.testing.assert_array_equal(sol.stack("y"), again.stack("y"))


@pytest.mark.parametrize("x0_known", [True, False])
def test_identification_stays_consistent_with_random_initial_states(x0_known: bool) -> None:
    rec = _run(3, x0_std=(1e-2, 5e-3), x0_known=x0_known).records[-1]
    # noise of 1e-3 m on 3 x 200 samples: the estimate is within a few standard errors
    assert np.all(np.abs(rec.estimate - TRUTH) <= 4.0 * rec.std_errors)
    assert np.all(rec.std_errors < 0.05 * TRUTH)
