"""Output-error identification: manufactured data with known parameters."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from ailc_mj.identification import (
    IdentificationOptions,
    IdStatus,
    TrialData,
    arx_initial_estimate,
    identify,
    integral_initial_estimate,
)
from ailc_mj.model import SpringMassDamper, lifted
from ailc_mj.model.reference import reference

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


def test_global_search_escapes_a_local_minimum_without_the_equation_error_starts(monkeypatch):
    """Without the ARX and integral starts, the grid stage must still find the truth.

    From the corner (zeta, omega_n) = (0.001, 20) of the bounds a purely local
    Levenberg-Marquardt search stalls in a local minimum (measured: it ends near
    (0.004, 20)); the global search must not.
    """
    import ailc_mj.identification.output_error as search

    monkeypatch.setattr(search, "arx_initial_estimate", lambda trials, dt: None)
    monkeypatch.setattr(search, "integral_initial_estimate", lambda trials, dt, mass, **kw: None)
    u, y = _first_trial((5.0, 5.0), 0.01, 1000)
    data = [TrialData(u, y, np.zeros(2))]
    start = [0.001, 20.0]
    local = identify(data, family=FAM, dt=0.01, initial=start, options=IdentificationOptions(grid_size=0))
    assert np.max(np.abs(local.params / TRUTH - 1)) > 0.5  # the trap is real
    assert local.status is IdStatus.POOR_FIT  # and, noise-free, it says so (residual > 0.5 output RMS)
    glob = identify(data, family=FAM, dt=0.01, initial=start, options=OPTS)
    np.testing.assert_allclose(glob.params, TRUTH, rtol=1e-6)
    assert glob.cost < 1e-12 * local.cost
    assert glob.status is IdStatus.CONVERGED
    assert glob.starts >= 2


def test_integral_estimate_is_exact_on_noise_free_data_and_barely_biased_by_noise():
    """The integral equation-error fit: O(dt^4) quadrature, so noise-free it is the truth to
    ~1e-6 on both grids (measured 1e-9 .. 1e-6); with 1 mm noise on a 0.27 m RMS output it
    stays within 3 % (measured 2 % at dt 0.01), where the ARX fit gives no valid poles."""
    for dt, n in [(0.01, 1000), (0.001, 10000)]:
        u, y = _first_trial((5.0, 5.0), dt, n)
        est = integral_initial_estimate([TrialData(u, y)], dt, FAM.mass)
        np.testing.assert_allclose(est, TRUTH, rtol=1e-5)
        noisy = y + 1e-3 * np.random.default_rng(1).standard_normal(n)
        est = integral_initial_estimate([TrialData(u, noisy)], dt, FAM.mass)
        np.testing.assert_allclose(est, TRUTH, rtol=0.03)
    # a stiffness the noise pushes negative is clipped onto the box, keeping c = 2 m zeta wn
    u, y = _first_trial((5.0, 5.0), 0.01, 1000)
    lo, hi = np.array([0.001, 0.5]), np.array([20.0, 20.0])
    est = integral_initial_estimate([TrialData(u, y)], 0.01, FAM.mass, lower=lo, upper=hi)
    assert est[1] == 0.5 and est[0] == pytest.approx(0.1 * 0.2 / 0.5, rel=1e-5)


def test_no_start_ends_above_its_start_and_the_result_is_the_lowest():
    """The seed-74 case of issue 8: truth (0.4006, 0.1384), 1 mm noise, start [5, 5].

    Before the fix the refinement from the grid's best point (20, 0.0052), cost 0.316,
    returned the box corner (0.001, 20) at cost 37.6 (the unevaluated clipped candidate),
    reported converged. Now every start ends at or below its own cost, the result is the
    minimum over them, and the estimate is the truth within 5 standard errors.
    """
    truth = np.array([0.4006434974857075, 0.13837111169756453])
    dt, n, sigma = 0.01, 1000, 1e-3
    u = 0.01 * lifted.solve(FAM.discretize((5.0, 5.0), dt), reference("paper", dt, n))
    y = FAM.discretize(truth, dt).simulate(u) + sigma * np.random.default_rng(0).standard_normal(n)
    data = [TrialData(u, y, np.zeros(2))]
    res = identify(data, family=FAM, dt=dt, initial=[5.0, 5.0], options=replace(OPTS, noise_std=sigma))
    assert res.status is IdStatus.CONVERGED
    assert np.all(np.abs(res.params - truth) < 5 * res.std_errors)
    assert np.all(res.end_costs <= res.start_costs)
    assert res.cost == np.min(res.end_costs)
    # the refinement that went wrong, run directly from the grid point
    from ailc_mj.identification.problem import Problem
    from ailc_mj.identification.search import levenberg_marquardt

    prob = Problem(data, FAM, dt, "zoh", 2, False)
    start = np.log([20.0, 0.00521000731])
    lo, hi = np.log(OPTS.lower), np.log(OPTS.upper)
    fit = levenberg_marquardt(prob, start, lo, hi, 0, OPTS)
    assert fit.start_cost == pytest.approx(prob.profile_cost(np.exp(start))[0], rel=1e-12)
    assert fit.cost <= fit.start_cost


@pytest.mark.parametrize("estimate_x0", [False, True])
def test_every_refinement_is_no_worse_than_its_start(estimate_x0):
    """Over random truths and starts (corners included): start_costs are the profile costs of
    the starts refined, each end cost is <= its start's, the result is the lowest."""
    rng = np.random.default_rng(3)
    lo, hi = np.log(OPTS.lower), np.log(OPTS.upper)
    from ailc_mj.identification.problem import Problem

    for _ in range(8):
        truth = np.exp(rng.uniform(lo, hi))
        start = np.exp(rng.choice([lo[0], hi[0]], 2)) if rng.random() < 0.3 else np.exp(rng.uniform(lo, hi))
        u, _ = _first_trial(start, 0.01, 1000)
        y = FAM.discretize(truth, 0.01).simulate(u, [0.02, -0.01]) + 1e-3 * rng.standard_normal(1000)
        data = [TrialData(u, y, np.array([0.02, -0.01]))]
        opts = replace(OPTS, noise_std=1e-3, estimate_x0=estimate_x0)
        res = identify(data, family=FAM, dt=0.01, initial=start, options=opts)
        assert res.starts == res.start_costs.shape[0] == res.end_costs.shape[0] >= 1
        assert np.all(res.end_costs <= res.start_costs)
        assert res.cost == np.min(res.end_costs)
        # the first start refined is the cheapest of the stage-1 starts, whose cost is the
        # profile cost there: the result is never worse than the current estimate
        prob = Problem(data, FAM, 0.01, "zoh", 2, estimate_x0)
        at_start = prob.profile_cost(np.clip(start, *np.exp([lo, hi])))[0] / 1e-6
        assert res.cost <= at_start * (1 + 1e-12)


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


def test_estimate_stays_inside_bounds_and_a_truth_outside_is_a_poor_fit():
    """Truth (0.1, 0.2) outside the box: the best fit sits on the bounds and cannot explain
    the data. Noise unknown: its residual RMS (0.24 m) is above half the output RMS (0.27 m);
    noise known (1 mm): far above the chi-square threshold. Poor fit wins over at_bound."""
    u, y = _first_trial((5.0, 5.0), 0.01, 1000)
    opts = IdentificationOptions(zeta_bounds=(0.2, 1.0), omega_n_bounds=(0.5, 2.0))
    for noise in (None, 1e-3):
        yn = y if noise is None else y + noise * np.random.default_rng(0).standard_normal(1000)
        res = identify(
            [TrialData(u, yn, np.zeros(2))],
            family=FAM,
            dt=0.01,
            initial=[0.5, 1.0],
            options=replace(opts, noise_std=noise),
        )
        assert 0.2 <= res.params[0] <= 1.0 and 0.5 <= res.params[1] <= 2.0
        assert res.params[0] == pytest.approx(0.2) or res.params[1] == pytest.approx(0.5)
        assert res.status is IdStatus.POOR_FIT and not res.status.usable
        assert res.rms_residual > res.rms_threshold
        assert "not used" in res.status.message
        assert np.all(np.isnan(res.std_errors))  # both coordinates on a bound


def test_a_good_fit_on_a_bound_is_at_bound_with_a_nan_standard_error():
    """Truth zeta = 0.1 exactly on the lower bound, 1 mm noise.

    Noise seed 0: the unconstrained minimum lies below the bound (measured), so the fit is
    held on it. Seed 1: the fit is inside, zeta = 0.10019, but the bound is within one of
    its standard errors (2.6e-4, measured with the box widened). Both explain the data
    (usable), say at_bound and give no standard error for zeta; that of omega_n is
    conditional on zeta, so below the one of the widened box where both are free.
    """
    u, y = _first_trial((5.0, 5.0), 0.01, 1000)
    opts = IdentificationOptions(zeta_bounds=(0.1, 1.0), omega_n_bounds=(0.01, 2.0), noise_std=1e-3)
    wide = replace(opts, zeta_bounds=(0.01, 1.0))
    for seed in (0, 1):
        data = [TrialData(u, y + 1e-3 * np.random.default_rng(seed).standard_normal(1000), np.zeros(2))]
        at = identify(data, family=FAM, dt=0.01, initial=[0.5, 1.0], options=opts)
        free = identify(data, family=FAM, dt=0.01, initial=[0.5, 1.0], options=wide)
        assert at.status is IdStatus.AT_BOUND and at.status.usable
        assert at.rms_residual < at.rms_threshold
        assert np.isnan(at.std_errors[0]) and 0.0 < at.std_errors[1] < free.std_errors[1]
        assert abs(at.params[1] - 0.2) < 5 * at.std_errors[1]
        assert free.status is IdStatus.CONVERGED and np.all(np.isfinite(free.std_errors))
        assert np.all(np.abs(free.params - TRUTH) < 5 * free.std_errors)
        if seed == 0:
            assert at.params[0] == 0.1 and free.params[0] < 0.1  # held on the bound
        else:
            assert 0.1 < at.params[0] == pytest.approx(free.params[0], rel=1e-9)
            assert at.params[0] - 0.1 < free.std_errors[0]


def test_poor_fit_threshold_is_the_chi_square_quantile():
    """rms_threshold^2 n / sigma^2 is the 1e-6 upper-tail quantile of chi-square with
    n - 2 (x0 known) or n - 4 (x0 estimated) degrees of freedom; checked against
    scipy.stats.chi2.isf, an independent implementation of the same quantile."""
    import scipy.stats

    u, y = _first_trial((5.0, 5.0), 0.01, 1000)
    y = y + 1e-3 * np.random.default_rng(2).standard_normal(1000)
    for estimate_x0, dof in ((False, 998), (True, 996)):
        opts = replace(OPTS, noise_std=1e-3, estimate_x0=estimate_x0)
        res = identify([TrialData(u, y, np.zeros(2))], family=FAM, dt=0.01, initial=[5.0, 5.0], options=opts)
        expected = 1e-3 * np.sqrt(scipy.stats.chi2.isf(1e-6, dof) / 1000)
        assert res.rms_threshold == pytest.approx(expected, rel=1e-10)
        assert res.status is IdStatus.CONVERGED


def test_noise_only_with_unknown_noise_is_a_poor_fit():
    """An input was applied but the output is sensor noise alone (no plant response): with
    the noise unknown, the best fit explains under 75 % of the output's mean square."""
    u, _ = _first_trial((5.0, 5.0), 0.01, 1000)
    y = 1e-3 * np.random.default_rng(0).standard_normal(1000)
    res = identify([TrialData(u, y, np.zeros(2))], family=FAM, dt=0.01, initial=[0.5, 1.0], options=OPTS)
    assert res.status is IdStatus.POOR_FIT
    assert res.rms_threshold == pytest.approx(0.5 * np.sqrt(np.mean(y**2)))


def test_model_outside_the_class_is_a_poor_fit_with_known_noise():
    """A third-order plant (the slider behind a first-order lag with a 0.3 s time constant):
    no (zeta, omega_n) explains its output to a 1 mm noise level."""
    import scipy.signal

    from ailc_mj.model import DiscreteModel

    dt, n, tau = 0.01, 1000, 0.3
    u, _ = _first_trial((5.0, 5.0), dt, n)
    a = np.array([[0.0, 1.0, 0.0], [-0.04, -0.04, 1.0], [0.0, 0.0, -1.0 / tau]])
    b = np.array([[0.0], [0.0], [1.0 / tau]])
    phi, theta, *_ = scipy.signal.cont2discrete((a, b, np.eye(3)[:1], np.zeros((1, 1))), dt, method="zoh")
    y = DiscreteModel(phi=phi, theta=theta[:, 0], c=np.eye(3)[0], dt=dt).simulate(u)
    y = y + 1e-3 * np.random.default_rng(0).standard_normal(n)
    res = identify(
        [TrialData(u, y, np.zeros(2))], family=FAM, dt=dt, initial=[0.1, 0.2], options=replace(OPTS, noise_std=1e-3)
    )
    assert res.status is IdStatus.POOR_FIT
    assert res.rms_residual > 2 * res.rms_threshold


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
    with pytest.raises(ValueError, match=r"grid_size must be 0 \(no grid\) or >= 2, got 1"):
        IdentificationOptions(grid_size=1)
    with pytest.raises(ValueError, match="grid_starts must be >= 1, got 0"):
        IdentificationOptions(grid_starts=0)
    with pytest.raises(ValueError, match="poor_fit_tail <= accept_tail"):
        IdentificationOptions(accept_tail=1e-6, poor_fit_tail=1e-3)
    with pytest.raises(ValueError, match="max_unexplained must be in"):
        IdentificationOptions(max_unexplained=0.0)


def test_a_warm_start_is_judged_by_its_own_linearization(monkeypatch):
    """Issue 12: with x0 known and the current estimate already explaining the data, identify
    refines it from the residual and Jacobian it computed to judge it (no separate cost
    evaluation, no global stage), and reaches the same fit as from a cold start."""
    from ailc_mj.identification import multistart, output_error
    from ailc_mj.identification.problem import Problem

    rng = np.random.default_rng(12)
    u, y = _first_trial((0.12, 0.19), 0.01, 1000)
    sigma = 1e-5
    y = y + sigma * rng.standard_normal(y.shape)
    opts = replace(OPTS, noise_std=sigma)
    trial = [TrialData(u, y, np.zeros(2))]
    cold = identify(trial, family=FAM, dt=0.01, initial=[5.0, 5.0], options=opts)
    counts = {"profile_cost": 0, "residual_and_jacobian": 0, "grid": 0}
    for name in ("profile_cost", "residual_and_jacobian"):
        orig = getattr(Problem, name)

        def counted(self, *a, _orig=orig, _name=name):
            counts[_name] += 1
            return _orig(self, *a)

        monkeypatch.setattr(Problem, name, counted)
    grid = multistart.grid_stage

    def counted_grid(*a, **k):
        counts["grid"] += 1
        return grid(*a, **k)

    monkeypatch.setattr(output_error, "grid_stage", counted_grid)
    warm = identify(trial, family=FAM, dt=0.01, initial=cold.params * (1 + 1e-4), options=opts)
    assert warm.status is IdStatus.CONVERGED and cold.status is IdStatus.CONVERGED
    assert counts["profile_cost"] == 0 and counts["grid"] == 0
    # the linearization at the start is not repeated by the refinement (each LM iteration adds one)
    assert counts["residual_and_jacobian"] <= warm.iterations
    # the same minimum: within a small fraction of the standard errors
    assert np.all(np.abs(warm.params - cold.params) < 1e-3 * cold.std_errors)
