"""Output-error identification: manufactured data with known parameters."""

from __future__ import annotations

import numpy as np
import pytest

from ailc_mj import lifted
from ailc_mj.identification import (
    IdentificationOptions,
    IdStatus,
    TrialData,
    arx_initial_estimate,
    identify,
)
from ailc_mj.model import SpringMassDamper
from ailc_mj.reference import reference

FAM = SpringMassDamper(1.0)
TRUTH = np.array([0.1, 0.2])
OPTS = IdentificationOptions(zeta_bounds=(0.001, 20.0), omega_n_bounds=(0.001, 20.0))


def _first_trial(start, dt, n):
    """The input the controller applies in trial 1 from the estimate ``start`` (lam = 0.99)."""
    r = reference("paper", dt, n)
    u = 0.01 * lifted.solve(FAM.discretize(start, dt), r)
    return u, FAM.discretize(TRUTH, dt).simulate(u)


def test_paper_case1_start_recovers_truth():
    u, y = _first_trial((5.0, 5.0), 0.01, 1000)
    res = identify([TrialData(u, y, np.zeros(2))], family=FAM, dt=0.01, initial=[5.0, 5.0], options=OPTS)
    assert res.status is IdStatus.CONVERGED
    np.testing.assert_allclose(res.params, TRUTH, rtol=1e-8)
    assert res.rms_residual < 1e-10


@pytest.mark.parametrize("dt,n", [(0.01, 1000), (0.001, 10000)])
def test_recovers_truth_from_every_start_of_a_log_grid(dt, n):
    """Issue 2: within 0.5% from each start of a 10 x 10 log grid over [0.01, 10]^2."""
    worst = 0.0
    for z0 in np.logspace(-2, 1, 10):
        for w0 in np.logspace(-2, 1, 10):
            u, y = _first_trial((z0, w0), dt, n)
            res = identify([TrialData(u, y, np.zeros(2))], family=FAM, dt=dt, initial=[z0, w0], options=OPTS)
            worst = max(worst, float(np.max(np.abs(res.params / TRUTH - 1))))
    assert worst < 5e-3


def test_global_search_escapes_a_local_minimum_without_arx(monkeypatch):
    """Without the ARX start, the grid stage must still find the truth.

    From the corner (zeta, omega_n) = (0.001, 20) of the bounds a purely local
    Levenberg-Marquardt search stalls in a local minimum (measured: it ends near
    (0.004, 20)); the global search must not.
    """
    import ailc_mj.identification as ident

    monkeypatch.setattr(ident, "arx_initial_estimate", lambda trials, dt: None)
    u, y = _first_trial((5.0, 5.0), 0.01, 1000)
    data = [TrialData(u, y, np.zeros(2))]
    start = [0.001, 20.0]
    local = identify(data, family=FAM, dt=0.01, initial=start, options=IdentificationOptions(grid_size=0))
    assert np.max(np.abs(local.params / TRUTH - 1)) > 0.5  # the trap is real
    glob = identify(data, family=FAM, dt=0.01, initial=start, options=OPTS)
    np.testing.assert_allclose(glob.params, TRUTH, rtol=1e-6)
    assert glob.cost < 1e-12 * local.cost
    assert glob.starts == 2


def test_arx_is_exact_on_noise_free_zoh_data():
    u, y = _first_trial((0.5, 0.5), 0.01, 1000)
    np.testing.assert_allclose(arx_initial_estimate([TrialData(u, y)], 0.01), TRUTH, rtol=1e-6)


def test_uninformative_trial_keeps_estimate():
    z = np.zeros(100)
    res = identify([TrialData(z, z, np.zeros(2))], family=FAM, dt=0.01, initial=[5.0, 5.0], options=OPTS)
    assert res.status is IdStatus.NO_INFORMATION
    np.testing.assert_array_equal(res.params, [5.0, 5.0])
    assert "no information" in res.status.message
    noisy = np.random.default_rng(0).normal(0.0, 1e-3, 100)  # noise only: still nothing to learn
    res = identify([TrialData(z, noisy, np.zeros(2))], family=FAM, dt=0.01, initial=[5.0, 5.0], options=OPTS)
    assert res.status is IdStatus.NO_INFORMATION


def test_estimate_stays_inside_bounds():
    u, y = _first_trial((5.0, 5.0), 0.01, 1000)
    opts = IdentificationOptions(zeta_bounds=(0.2, 1.0), omega_n_bounds=(0.5, 2.0))
    res = identify([TrialData(u, y, np.zeros(2))], family=FAM, dt=0.01, initial=[0.5, 1.0], options=opts)
    assert 0.2 <= res.params[0] <= 1.0 and 0.5 <= res.params[1] <= 2.0
    assert res.params[0] == pytest.approx(0.2) or res.params[1] == pytest.approx(0.5)


def test_joint_initial_state_estimate():
    dt, n = 0.01, 1000
    x0 = np.array([0.3, -0.1])
    u = np.sin(np.linspace(0, 20, n))
    y = FAM.discretize(TRUTH, dt).simulate(u, x0)
    opts = IdentificationOptions(estimate_x0=True)
    res = identify([TrialData(u, y)], family=FAM, dt=dt, initial=[1.0, 1.0], options=opts)
    np.testing.assert_allclose(res.params, TRUTH, rtol=1e-6)
    np.testing.assert_allclose(res.x0[0], x0, rtol=1e-6)


def test_noise_weighting_gives_consistent_standard_errors():
    dt, n, sigma = 0.01, 1000, 1e-3
    u, y0 = _first_trial((0.08, 0.22), dt, n)
    rng = np.random.default_rng(7)
    y = y0 + sigma * rng.standard_normal(n)
    res = identify(
        [TrialData(u, y, np.zeros(2))],
        family=FAM,
        dt=dt,
        initial=[0.08, 0.22],
        options=IdentificationOptions(noise_std=sigma),
    )
    assert np.all(np.abs(res.params - TRUTH) < 5 * res.std_errors)
    # the weighted cost of a right model is about N / 2
    assert 0.4 * n < res.cost < 0.6 * n


def test_bad_trials_rejected():
    with pytest.raises(ValueError, match="at least one trial"):
        identify([], family=FAM, dt=0.01, initial=[1, 1])
    with pytest.raises(ValueError, match="same shape"):
        identify([TrialData(np.zeros(5), np.zeros(4))], family=FAM, dt=0.01, initial=[1, 1])
    with pytest.raises(ValueError, match="finite"):
        identify([TrialData(np.full(5, np.nan), np.zeros(5))], family=FAM, dt=0.01, initial=[1, 1])
    with pytest.raises(ValueError, match="zeta_bounds"):
        IdentificationOptions(zeta_bounds=(1.0, 0.5))
