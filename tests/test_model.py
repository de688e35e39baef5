"""The nominal model: closed forms, scipy's cont2discrete, plain loops, finite differences."""

from __future__ import annotations

import itertools
import math

import mpmath as mp
import numpy as np
import pytest
from scipy.signal import cont2discrete

from ailc_mj.model import SpringMassDamper, params_from_physical, physical_from_params

PARAMS = [(0.1, 0.2), (5.0, 5.0), (0.01, 10.0), (2.0, 0.05), (1.0, 1.0)]


def _loop_simulate(phi, theta, c, u, x0):
    """Independent reference: the state recursion x(i+1) = Phi x(i) + Theta u(i), y = C x(i+1)."""
    x = np.array(x0, dtype=float)
    out = []
    for ui in u:
        x = phi @ x + theta * ui
        out.append(c @ x)
    return np.array(out)


@pytest.mark.parametrize("params", PARAMS)
@pytest.mark.parametrize("dt", [0.01, 0.001])
def test_zoh_matches_cont2discrete(params, dt):
    fam = SpringMassDamper(mass=2.0)
    a, b, c = fam.continuous(params)
    phi, theta, *_ = cont2discrete((a, b[:, None], c[None], np.zeros((1, 1))), dt, method="zoh")
    d = fam.discretize(params, dt)
    # both are a 3x3 matrix exponential: agreement to a few ulps of the entries
    np.testing.assert_allclose(d.phi, phi, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(d.theta, theta[:, 0], rtol=1e-12, atol=1e-18)


def test_taylor_order2_is_the_correct_series():
    zeta, wn, dt = 0.1, 0.2, 0.01
    d = SpringMassDamper(1.0).discretize((zeta, wn), dt, method="taylor", order=2)
    a = np.array([[0, 1], [-(wn**2), -2 * zeta * wn]])
    b = np.array([0.0, 1.0])
    # Phi - I is the series without its constant term, to the rounding of its few terms;
    # Phi = I + (Phi - I) rounded, so to half an ulp of 1 (1.1e-16) plus that.
    np.testing.assert_allclose(d.phi_minus_identity, a * dt + a @ a * dt**2 / 2, rtol=1e-14, atol=0)
    np.testing.assert_allclose(d.phi, np.eye(2) + a * dt + a @ a * dt**2 / 2, rtol=0, atol=2.3e-16)
    # Theta = dt B + dt^2 A B / 2: Theta[0] = dt^2/2 (the paper prints dt^2), Theta[1] = dt - zeta wn dt^2
    np.testing.assert_allclose(d.theta, [dt**2 / 2, dt - zeta * wn * dt**2], rtol=1e-14)
    np.testing.assert_allclose(d.theta, dt * b + dt**2 * a @ b / 2, rtol=1e-14)


def test_taylor_converges_to_zoh_with_order():
    fam = SpringMassDamper(1.0)
    p, dt = (5.0, 5.0), 0.01  # a stiff estimate: |A dt| = 0.5, so the orders are distinguishable
    exact = fam.discretize(p, dt)
    orders = range(2, 9)  # order 1 is refused: C Theta = 0 (test_bad_arguments)
    errs = [np.abs(fam.discretize(p, dt, method="taylor", order=order).phi - exact.phi).max() for order in orders]
    assert all(e2 < e1 for e1, e2 in itertools.pairwise(errs))
    # the truncation error of order l is about |A dt|^(l+1) / (l+1)!
    norm = np.linalg.norm(fam.continuous(p)[0] * dt, 2)
    for order, err in zip(orders, errs, strict=True):
        assert err <= 2 * norm ** (order + 1) / math.factorial(order + 1)


@pytest.mark.parametrize("method", ["zoh", "taylor"])
def test_simulate_free_response_and_markov_match_plain_loops(method):
    fam = SpringMassDamper(1.5)
    d = fam.discretize((0.3, 1.7), 0.01, method=method, order=3)
    rng = np.random.default_rng(1)
    u = rng.standard_normal(300)
    x0 = np.array([0.2, -0.4])
    ref = _loop_simulate(d.phi, d.theta, d.c, u, x0)
    np.testing.assert_allclose(d.simulate(u, x0), ref, rtol=1e-10, atol=1e-12 * np.abs(ref).max())
    free = _loop_simulate(d.phi, d.theta, d.c, np.zeros(300), x0)
    np.testing.assert_allclose(d.free_response(x0, 300), free, rtol=1e-10, atol=1e-13)
    h = [d.c @ np.linalg.matrix_power(d.phi, j - 1) @ d.theta for j in range(1, 51)]
    np.testing.assert_allclose(d.markov(50), h, rtol=1e-10)
    assert d.first_markov == pytest.approx(h[0], rel=1e-15)


@pytest.mark.parametrize("method,order", [("zoh", 2), ("taylor", 2), ("taylor", 4)])
def test_sensitivities_match_finite_differences(method, order):
    fam = SpringMassDamper(1.0)
    p = np.array([0.1, 0.2])
    dt = 0.01
    rng = np.random.default_rng(2)
    u = rng.standard_normal(400)
    x0 = np.array([0.1, 0.3])
    s = fam.discretize_with_sensitivity(p, dt, method=method, order=order)
    y = s.model.simulate(u, x0)
    gamma = s.output(u, y, x0)
    for i in range(2):
        # Matrix sensitivities, central differences: truncation O(h^2) ~ 1e-8 relative at
        # h = 1e-4 relative step; rounding ~ eps / h.
        h = 1e-4 * p[i]
        dp = np.zeros(2)
        dp[i] = h
        plus = fam.discretize(p + dp, dt, method=method, order=order)
        minus = fam.discretize(p - dp, dt, method=method, order=order)
        # atol: entries of Phi are ~1, so rounding alone gives eps / (2h) ~ 1e-11 absolute.
        np.testing.assert_allclose(s.dphi[i], (plus.phi - minus.phi) / (2 * h), rtol=1e-6, atol=1e-10)
        np.testing.assert_allclose(s.dtheta[i], (plus.theta - minus.theta) / (2 * h), rtol=1e-6, atol=1e-12)
        # Output sensitivities: the plain state loop as the reference simulator (independent
        # of the filter form); poles near z = 1 amplify rounding, measured ~1e-8 at this step.
        fd = (
            _loop_simulate(plus.phi, plus.theta, plus.c, u, x0) - _loop_simulate(minus.phi, minus.theta, minus.c, u, x0)
        ) / (2 * h)
        np.testing.assert_allclose(gamma[i], fd, rtol=0, atol=1e-6 * np.abs(fd).max())


def test_physical_round_trip():
    k, c = physical_from_params(1.0, 0.1, 0.2)
    assert (k, c) == pytest.approx((0.04, 0.04), rel=1e-15)
    assert params_from_physical(3.0, *physical_from_params(3.0, 0.7, 2.5)) == pytest.approx((0.7, 2.5), rel=1e-14)


@pytest.mark.parametrize(
    "kwargs,match",
    [
        ({"params": (0.1,)}, r"shape \(2,\)"),
        ({"params": (0.1, -0.2)}, "finite and positive"),
        ({"dt": 0.0}, "dt must be a positive"),
        ({"method": "bilinear"}, "discretization must be one of"),
        ({"method": "taylor", "order": 0}, "taylor_order"),
        ({"method": "taylor", "order": 1}, r"taylor_order must be an integer >= 2 \(order 1 gives C Theta = 0"),
    ],
)
def test_bad_arguments(kwargs, match):
    args = {"params": (0.1, 0.2), "dt": 0.01, **kwargs}
    with pytest.raises(ValueError, match=match):
        SpringMassDamper(1.0).discretize(args.pop("params"), args.pop("dt"), **args)


def test_bad_mass():
    with pytest.raises(ValueError, match="mass must be a positive"):
        SpringMassDamper(0.0)


def test_expm_minus_identity_matches_scipy():
    """exp(x) - I by delta-form scaling and squaring against scipy's Pade expm, over the norms met here."""
    import scipy.linalg

    from ailc_mj.model import expm_minus_identity

    rng = np.random.default_rng(4)
    for scale in (1e-6, 1e-3, 0.1, 1.0, 8.0):
        for size in (3, 6):
            x = scale * rng.standard_normal((size, size))
            e = scipy.linalg.expm(x)
            # relative to the largest entry of exp(x); squaring s times loses ~s ulps
            np.testing.assert_allclose(np.eye(size) + expm_minus_identity(x), e, rtol=0, atol=1e-13 * np.abs(e).max())


@pytest.mark.parametrize("scale", [1e-8, 1e-4, 0.3, 3.0])
def test_expm_minus_identity_keeps_relative_precision(scale):
    """Against mpmath's 40-digit expm: exp(x) - I to ~1e-15 *relative to itself*, even where
    it is 1e-8 of the identity (scipy's expm(x) - I would keep only ~1e-8 of it there)."""
    from ailc_mj.model import expm_minus_identity

    rng = np.random.default_rng(5)
    x = scale * rng.standard_normal((3, 3))
    mp.mp.dps = 40
    ref = mp.expm(mp.matrix(x.tolist())) - mp.eye(3)
    ref = np.array([[float(ref[i, j]) for j in range(3)] for i in range(3)])
    # rounding of a 12-term series and up to 5 doublings: measured < 1e-15 of max|entry|
    np.testing.assert_allclose(expm_minus_identity(x), ref, rtol=0, atol=4e-15 * np.abs(ref).max())


# --- exactness against extended precision (issue 8, item 4) ---------------------------------
# The reference is the exact ZOH recursion (40-digit matrix exponential and arithmetic) of the
# same double continuous model. The target is 1e-12 relative (of the output's peak); the
# delta-form engine measures 2e-15 .. 7e-16 here, the old transfer-function filter 8e-10
# (dt = 1e-3) and 1e-7 (dt = 1e-4), a plain double state loop 2e-13 and 1.4e-12.

FINE = [(1e-3, 10_000)]


def _fine_input(dt: float, n: int) -> np.ndarray:
    t = np.arange(n) * dt
    return np.sin(4.1 * t) + 0.3 * np.random.default_rng(0).standard_normal(n)


@pytest.mark.parametrize("params", [(0.1, 0.2), (5.0, 5.0), (0.01, 0.02)])
@pytest.mark.parametrize("dt,n", FINE)
def test_simulate_free_response_markov_are_exact_zoh(params, dt, n):
    import mp_reference as ref

    fam = SpringMassDamper(1.0)
    a, b, c = fam.continuous(params)
    phi, theta = ref.zoh(a, b, dt)
    model = fam.discretize(params, dt)
    u, x0 = _fine_input(dt, n), np.array([0.1, -0.2])
    y_ref = ref.simulate(phi, theta, c, u, x0)
    assert np.abs(model.simulate(u, x0) - y_ref).max() <= 1e-12 * np.abs(y_ref).max()
    free_ref = ref.simulate(phi, theta, c, np.zeros(n), x0)
    assert np.abs(model.free_response(x0, n) - free_ref).max() <= 1e-12 * np.abs(free_ref).max()
    # h_j = C Phi^(j-1) Theta: h_1 = C Theta, then the free response from x0 = Theta
    theta_d = np.array([float(theta[0]), float(theta[1])])
    h_ref = np.concatenate([[theta_d[0]], ref.simulate(phi, theta, c, np.zeros(n - 1), theta_d)])
    assert np.abs(model.markov(n) - h_ref).max() <= 1e-12 * np.abs(h_ref).max()


@pytest.mark.parametrize("params", [(0.1, 0.2), (2.0, 0.05)])
def test_finest_grid_is_exact_zoh_by_the_closed_form(params):
    """dt = 1e-4, N = 1e5: the exact response to sampled sinusoids at 60 samples, O(1) each."""
    import mp_reference as ref

    dt, n = 1e-4, 100_000
    fam = SpringMassDamper(1.0)
    a, b, c = fam.continuous(params)
    phi, theta = ref.zoh(a, b, dt)
    amps, freqs = [1.0, 0.5j], [ref.dyadic(4.1 * dt), ref.dyadic(0.37 * dt)]
    u = ref.sinusoid_input(amps, freqs, n)
    samples = np.unique(np.linspace(1, n, 60).astype(int))
    y_ref = ref.sinusoid_response(phi, theta, c, amps, freqs, samples)
    y = fam.discretize(params, dt).simulate(u)
    assert np.abs(y[samples - 1] - y_ref).max() <= 1e-12 * np.abs(y_ref).max()


@pytest.mark.slow
def test_finest_grid_is_exact_zoh_by_the_full_recursion():
    """dt = 1e-4, N = 1e5, random input and x0, every sample (a 1e5-step mpmath loop, ~2 s)."""
    import mp_reference as ref

    dt, n = 1e-4, 100_000
    fam = SpringMassDamper(1.0)
    a, b, c = fam.continuous((0.1, 0.2))
    phi, theta = ref.zoh(a, b, dt)
    u, x0 = _fine_input(dt, n), np.array([0.1, -0.2])
    y_ref = ref.simulate(phi, theta, c, u, x0)
    assert np.abs(fam.discretize((0.1, 0.2), dt).simulate(u, x0) - y_ref).max() <= 1e-12 * np.abs(y_ref).max()


@pytest.mark.parametrize("dt", [1e-2, 1e-3, 1e-4])
def test_dc_gain_is_exact(dt):
    """sum_j h_j = C (I - Phi)^-1 Theta = -C E^-1 Theta = 1 / (m omega_n^2) exactly for ZOH.

    From Phi - I itself (delta form) this holds to rounding; from Phi - I formed in double
    it would lose eps / |A dt|^2 (the old transfer function was off by 2.8e-9 at dt = 1e-3)."""
    m, (zeta, wn) = 2.0, (0.1, 0.2)
    d = SpringMassDamper(m).discretize((zeta, wn), dt)
    dc = -d.c @ np.linalg.solve(d.phi_minus_identity, d.theta)
    # cond(E) ~ 1 / (zeta omega_n dt)... the solve's rounding: measured < 1e-14
    assert dc == pytest.approx(1.0 / (m * wn**2), rel=1e-13)


def test_output_sensitivities_are_exact_on_the_fine_grid():
    """gamma = dY/dP against central differences of the 40-digit ZOH recursion (h = 1e-12 P:
    truncation ~1e-24, rounding ~1e-28, so the reference is exact to double)."""
    import mp_reference as ref

    dt, n = 1e-3, 10_000
    p = np.array([0.1, 0.2])
    fam = SpringMassDamper(1.0)
    u, x0 = _fine_input(dt, n), np.array([0.1, -0.2])
    s = fam.discretize_with_sensitivity(p, dt)
    gamma = s.output(u, None, x0)

    for i in range(2):
        with mp.workdps(ref.DPS):
            h = mp.mpf(1e-12) * mp.mpf(p[i])
            outs = []
            for sign in (1, -1):
                q = [mp.mpf(float(v)) for v in p]
                q[i] += sign * h
                zeta, wn = q
                m = mp.matrix([[0, 1, 0], [-(wn**2), -2 * zeta * wn, 1], [0, 0, 0]])
                f = mp.expm(m * mp.mpf(dt))
                phi, theta = f[:2, :2], f[:2, 2]
                outs.append(_mp_outputs(phi, theta, u, x0))
            fd = [float((a - b) / (2 * h)) for a, b in zip(*outs, strict=True)]
        fd = np.array(fd)
        # measured 1.2e-14 (zeta) and 1.4e-15 (omega_n); the filter form gave 2.2e-9 and 6.6e-10
        assert np.abs(gamma[i] - fd).max() <= 1e-12 * np.abs(fd).max()


def _mp_outputs(phi, theta, u, x0):
    """The position y(1) .. y(N) as mpf (no rounding to double: differences of it are taken)."""
    p00, p01, p10, p11 = phi[0, 0], phi[0, 1], phi[1, 0], phi[1, 1]
    t0, t1 = theta[0], theta[1]
    x, v = mp.mpf(float(x0[0])), mp.mpf(float(x0[1]))
    out = []
    for ui in u.tolist():
        w = mp.mpf(ui)
        x, v = p00 * x + p01 * v + t0 * w, p10 * x + p11 * v + t1 * w
        out.append(x)
    return out


def test_stacked_expm_is_each_matrix_expm_bit_for_bit():
    """The Van Loan blocks run as one stacked series (issue 12): each result is exactly
    :func:`expm_minus_identity` of its matrix, whether the stack shares one squaring count or not."""
    from ailc_mj.model.expm import _expm_minus_identity_stack, expm_minus_identity

    rng = np.random.default_rng(12)
    same = 0.3 * rng.standard_normal((3, 6, 6))
    mixed = same * np.array([1.0, 40.0, 1e-3])[:, None, None]
    for xs in (same, mixed):
        out = _expm_minus_identity_stack(xs)
        for x, o in zip(xs, out, strict=True):
            assert np.array_equal(o, expm_minus_identity(x))
