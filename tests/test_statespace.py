"""The blocked delta-form state-space engine against plain loops, dense lifted matrices, mpmath."""

from __future__ import annotations

import warnings

import mpmath as mp
import numpy as np
import pytest

from ailc_mj.model.statespace import BLOCK, StateSpace, powers_minus_identity


def _random_system(n: int, m: int, p: int, seed: int, *, radius: float = 0.97) -> StateSpace:
    """A random stable MIMO system with spectral radius ``radius``."""
    rng = np.random.default_rng(seed)
    phi = rng.standard_normal((n, n))
    phi *= radius / np.max(np.abs(np.linalg.eigvals(phi)))
    return StateSpace(
        e=phi - np.eye(n),
        b=rng.standard_normal((n, m)),
        c=rng.standard_normal((p, n)),
        d=rng.standard_normal((p, m)),
    )


def _loop(sys_: StateSpace, u: np.ndarray, x0: np.ndarray) -> np.ndarray:
    """Independent reference: the recursion sample by sample."""
    x = x0.copy()
    out = []
    for ui in u:
        out.append(sys_.c @ x + sys_.d @ ui)
        x = x + sys_.e @ x + sys_.b @ ui
    return np.array(out).reshape(u.shape[0], sys_.n_outputs)


def _dense(sys_: StateSpace, n: int) -> np.ndarray:
    """The lifted matrix ((n p) x (n m)): block (i, l) = D if i = l, C Phi^(i-l-1) B if i > l."""
    p, m = sys_.n_outputs, sys_.n_inputs
    phi = np.eye(sys_.n_states) + sys_.e
    g = np.zeros((n * p, n * m))
    h = [sys_.d] + [sys_.c @ np.linalg.matrix_power(phi, k - 1) @ sys_.b for k in range(1, n)]
    for i in range(n):
        for ell in range(i + 1):
            g[i * p : (i + 1) * p, ell * m : (ell + 1) * m] = h[i - ell]
    return g


# lengths around the block boundaries and across several levels (32, 32^2, 32^3)
@pytest.mark.parametrize("n_samples", [1, 2, BLOCK - 1, BLOCK, BLOCK + 1, 1000, BLOCK**2 + 1, 40_000])
def test_mimo_matches_a_plain_loop(n_samples):
    sys_ = _random_system(4, 2, 2, seed=1)
    rng = np.random.default_rng(2)
    u = rng.standard_normal((n_samples, 2))
    x0 = rng.standard_normal(4)
    ref = _loop(sys_, u, x0)
    # both round differently; a few hundred ulps of the output's size over 4e4 steps
    np.testing.assert_allclose(sys_.simulate(u, x0), ref, rtol=0, atol=1e-13 * np.abs(ref).max())
    free = _loop(sys_, np.zeros_like(u), x0)
    np.testing.assert_allclose(sys_.simulate(None, x0, n_samples=n_samples), free, rtol=0, atol=1e-13)


def test_adjoint_and_inverse_match_the_dense_lifted_matrix():
    sys_ = _random_system(4, 2, 2, seed=3, radius=0.9)
    n = 70  # three blocks: the levels are exercised, the dense matrix is small
    g = _dense(sys_, n)
    rng = np.random.default_rng(4)
    u = rng.standard_normal((n, 2))
    v = rng.standard_normal((n, 2))
    gu = g @ u.ravel()
    np.testing.assert_allclose(sys_.simulate(u).ravel(), gu, rtol=0, atol=1e-12 * np.abs(gu).max())
    adj = sys_.simulate_adjoint(v).ravel()
    np.testing.assert_allclose(adj, g.T @ v.ravel(), rtol=0, atol=1e-12 * np.abs(adj).max())
    # manufactured solution for the inverse system: y = G u, inverse(y) = u. A dominant D
    # keeps the zeros (the inverse's poles) inside the unit circle, so G is well conditioned.
    sys_ = StateSpace(e=sys_.e, b=sys_.b, c=sys_.c, d=sys_.d + 6.0 * np.eye(2))
    inv = sys_.inverse()
    assert np.max(np.abs(np.linalg.eigvals(np.eye(4) + inv.e))) < 1.0
    y = sys_.simulate(u)
    cond = np.linalg.cond(_dense(sys_, n))
    np.testing.assert_allclose(inv.simulate(y), u, rtol=0, atol=10 * np.finfo(float).eps * cond * np.abs(u).max())
    np.testing.assert_allclose(inv.simulate(y).ravel(), np.linalg.solve(_dense(sys_, n), y.ravel()), atol=1e-12)


def test_powers_minus_identity_keep_relative_precision():
    """P_r = Phi^r - I with Phi = I + E, |E| ~ 1e-9: against mpmath, relative to P_r itself.

    Forming Phi^r in double and subtracting I would keep only ~1e-7 of P_r here."""
    rng = np.random.default_rng(5)
    e = 1e-9 * rng.standard_normal((3, 3))
    got = powers_minus_identity(e, 40)
    with mp.workdps(40):
        phi = mp.eye(3) + mp.matrix(e.tolist())
        for r in (1, 2, 7, 32, 40):
            ref = phi**r - mp.eye(3)
            ref = np.array([[float(ref[i, j]) for j in range(3)] for i in range(3)])
            # doubling: ~log2(r) roundings of eps each
            np.testing.assert_allclose(got[r], ref, rtol=0, atol=1e-15 * np.abs(ref).max())


def test_delta_form_is_exact_where_a_plain_double_recursion_is_not():
    """Phi = I + E with |E| ~ 1e-6: 1e5 steps against mpmath.

    A plain ``x <- Phi x`` with Phi rounded to double carries a relative error ~1e-12 in E
    and drifts (measured 1.9e-12 at step 5e4 here); the engine keeps E and stays at rounding."""
    e = np.array([[-2e-9, 1e-4], [-4e-6, -4e-6]])  # the paper's plant at dt = 1e-4, roughly
    sys_ = StateSpace(e=e, b=np.zeros((2, 1)), c=np.array([[1.0, 0.0]]), d=np.zeros((1, 1)))
    n = 100_000
    x0 = np.array([1.0, 0.0])
    samples = np.array([1, 999, 50_000, n - 1])
    with mp.workdps(40):
        phi = mp.eye(2) + mp.matrix(e.tolist())
        ref = np.array([float((phi ** int(k) * mp.matrix(x0.tolist()))[0]) for k in samples])
    y = sys_.simulate(None, x0, n_samples=n)[:, 0]
    np.testing.assert_allclose(y[samples], ref, rtol=0, atol=1e-13)


def test_unstable_system_short_trial_has_no_overflow():
    """Powers beyond the trial's length are never formed (the last level is exact length)."""
    sys_ = _random_system(3, 1, 1, seed=6, radius=1.5)
    u = np.ones((BLOCK * 3 + 5, 1))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        y = sys_.simulate(u, np.ones(3))
    assert np.all(np.isfinite(y))


@pytest.mark.parametrize(
    "kwargs,match",
    [
        ({"b": np.zeros((3, 1))}, r"shapes \(n, n\), \(n, m\)"),
        ({"c": np.zeros((1, 3))}, r"shapes \(n, n\), \(n, m\)"),
        ({"d": np.zeros((2, 1))}, r"shapes \(n, n\), \(n, m\)"),
    ],
)
def test_bad_shapes(kwargs, match):
    args = {"e": np.zeros((2, 2)), "b": np.zeros((2, 1)), "c": np.zeros((1, 2)), "d": np.zeros((1, 1)), **kwargs}
    with pytest.raises(ValueError, match=match):
        StateSpace(**args)


def test_bad_inputs():
    sys_ = _random_system(2, 2, 1, seed=7)
    with pytest.raises(ValueError, match=r"u must have shape \(N, 2\), got \(10,\)"):
        sys_.simulate(np.zeros(10))
    with pytest.raises(ValueError, match=r"x0 must have shape \(2,\), got \(3,\)"):
        sys_.simulate(np.zeros((10, 2)), np.zeros(3))
    with pytest.raises(ValueError, match="only a square system"):
        sys_.inverse()


@pytest.mark.parametrize(("blk", "m", "p", "n"), [(32, 1, 1, 2), (32, 1, 2, 6), (7, 2, 3, 4), (1, 1, 1, 1)])
@pytest.mark.parametrize("next_level", [False, True])
def test_level_gather_equals_the_explicit_construction(blk, m, p, n, next_level):
    """The one-gather ``tw`` (issue 12) holds exactly the block-Toeplitz layout of its docstring:
    rebuilt here entry by entry from the Markov blocks ``H_k`` and the ``W_l`` (bitwise equal:
    the gather only moves values)."""
    from ailc_mj.model.statespace import _level

    rng = np.random.default_rng([blk, m, p, n])
    e = 0.05 * rng.standard_normal((n, n))
    if next_level:
        lev = _level(e, None, None, None, blk)
        m = p = n
        phi = [np.linalg.matrix_power(np.eye(n) + e, r) for r in range(blk + 1)]
        h = [np.zeros((n, n))] + [phi[k - 1] for k in range(1, blk)]
        w = [phi[blk - 1 - ll] for ll in range(blk)]
    else:
        b, c, d = rng.standard_normal((n, m)), rng.standard_normal((p, n)), rng.standard_normal((p, m))
        lev = _level(e, b, c, d, blk)
        phi = [np.linalg.matrix_power(np.eye(n) + e, r) for r in range(blk + 1)]
        h = [d] + [c @ phi[k - 1] @ b for k in range(1, blk)]
        w = [phi[blk - 1 - ll] @ b for ll in range(blk)]
    assert lev.tw.shape == (blk * m, blk * p + n) and lev.tw.flags.c_contiguous
    ref = np.zeros((blk * m, blk * p + n))
    for ll in range(blk):
        for r in range(ll, blk):
            ref[ll * m : (ll + 1) * m, r * p : (r + 1) * p] = h[r - ll].T
        ref[ll * m : (ll + 1) * m, blk * p :] = w[ll].T
    # the powers come from doubling in delta form, the reference from matrix_power: equal to rounding
    np.testing.assert_allclose(lev.tw, ref, rtol=1e-12, atol=1e-13 * np.abs(ref).max())
    # the structural zeros (r < l) are exact zeros
    for ll in range(blk):
        for r in range(ll):
            assert not np.any(lev.tw[ll * m : (ll + 1) * m, r * p : (r + 1) * p])


def test_recent_levels_are_reused_only_for_the_same_matrices():
    """The per-process cache of small levels (issue 12): a second system with bit-for-bit the
    same matrices reuses the levels (no new entry) and gives the same output; one ulp off in E
    builds its own, and its output equals a build from an empty cache."""
    from ailc_mj.model import statespace as ss

    rng = np.random.default_rng(3)
    e = np.array([[-1e-4, 1e-2], [-4e-6, -2e-3]])
    b, c, d = np.array([[5e-5], [1e-2]]), np.array([[1.0, 0.01]]), np.array([[5e-5]])
    u = rng.standard_normal((1000, 1))
    ss._RECENT_LEVELS.clear()
    y1 = StateSpace(e, b, c, d).simulate(u)
    entries = len(ss._RECENT_LEVELS)
    assert entries == 2  # N = 1000: two levels
    y2 = StateSpace(e.copy(), b.copy(), c.copy(), d.copy()).simulate(u)
    assert len(ss._RECENT_LEVELS) == entries and np.array_equal(y1, y2)
    e3 = e.copy()
    e3[0, 1] = np.nextafter(e3[0, 1], 1.0)
    y3 = StateSpace(e3, b, c, d).simulate(u)
    assert len(ss._RECENT_LEVELS) == entries + 2
    ss._RECENT_LEVELS.clear()
    assert np.array_equal(y3, StateSpace(e3, b, c, d).simulate(u))
    assert not np.array_equal(y1, y3)
    # a cached level is read-only: nothing downstream may change what another system reuses
    assert not next(iter(ss._RECENT_LEVELS.values())).tw.flags.writeable
