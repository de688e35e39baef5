"""The norm-optimal law's time-varying Riccati tail as chunked dense maps (issue 11, speed).

:class:`ailc_mj.control.riccati.LQTracking` precomputes the tail's two recursions (costate
backward, state forward) as dense maps per chunk, built by pairwise merging. References,
independent of those maps: the plain per-sample recursions of the module docstring written
out here from the per-step gains, and the dense least-squares solution on the lifted G
(:func:`ailc_mj.model.lifted.lifted_matrix`) where N is small.
"""

from __future__ import annotations

import numpy as np
import pytest

import mechanical_examples as ex
from ailc_mj.control import riccati
from ailc_mj.control.riccati import LQTracking
from ailc_mj.model import DiscreteModel, lifted


def _servo() -> DiscreteModel:
    return ex.servo_family().discretize(ex.SERVO_TRUE, 0.01)


def _arm() -> DiscreteModel:
    return ex.arm_family(4).discretize(ex.ARM_TRUE[:4], 0.01)


def _arm_one_output() -> DiscreteModel:
    """2 inputs, 1 output (m != p): the arm seen through its first joint angle only."""
    arm = _arm()
    return DiscreteModel(
        phi=arm.phi, theta=arm.theta, c=arm.c[:1], dt=arm.dt, phi_minus_identity=arm.phi_minus_identity
    )


MODELS = {"servo": _servo, "arm": _arm, "arm-1-output": _arm_one_output}


def _signal(model: DiscreteModel, n: int, channels: int, seed: int) -> np.ndarray:
    e = np.random.default_rng(seed).standard_normal((n, channels))
    return e[:, 0] if model.siso else e


def _plain(lq: LQTracking, err: np.ndarray) -> np.ndarray:
    """The module docstring's recursions, every step a loop, from the per-step gains."""
    model = lq.model
    ee = err.reshape(err.shape[0], -1)
    nn = ee.shape[0]
    gn = lq.gains(nn)
    th, c, e = model.input_matrix, model.output_matrix, model.phi_minus_identity
    n, m = th.shape

    def gain(arr: np.ndarray, i: int) -> np.ndarray:
        return arr[max(i - gn.stationary, 0)]

    s = np.zeros((nn, n))
    s[-1] = c.T @ ee[-1]
    for i in range(nn - 2, -1, -1):
        s[i] = c.T @ ee[i] + s[i + 1] + gain(gn.acl_minus_identity, i + 1).T @ s[i + 1]
    x, du = np.zeros(n), np.empty((nn, m))
    for i in range(nn):
        du[i] = gain(gn.f, i) @ s[i] - gain(gn.k, i) @ x
        x = x + e @ x + th @ du[i]
    return du[:, 0] if model.siso else du


def _weight(model: DiscreteModel, rel: float) -> float:
    # sigma_max of the lifted G at N = 200 (dense): the weight's scale, not a result under test
    return rel * float(np.linalg.norm(lifted.lifted_matrix(model, 200), 2)) ** 2


@pytest.mark.parametrize("name", sorted(MODELS))
def test_the_chunked_tail_equals_the_plain_recursion(name: str) -> None:
    """Several chunks, the first one partial, and a stationary part before them."""
    model = MODELS[name]()
    lq = LQTracking(model, _weight(model, 1e-4))  # tails of 160 (arm) .. 487 (servo) steps
    n = 3000
    gn = lq.gains(n)
    tail = n - gn.stationary
    assert gn.backward is not None and gn.stationary >= 2
    assert len(gn.backward_tail) >= 2 and len(gn.forward_tail) >= 2  # several chunks ...
    lengths = {ch.b - ch.a for ch in gn.backward_tail}
    assert len(lengths) == 2 and tail % max(lengths) != 0  # ... one of them partial
    assert gn.backward_tail[0].b == n and gn.backward_tail[-1].a == gn.stationary - 1
    assert gn.forward_tail[0].a == gn.stationary and gn.forward_tail[-1].b == n
    e = _signal(model, n, model.n_outputs, 1)
    got = lq.solve(e)
    ref = _plain(lq, e)
    # the same exact recursions, summed in another order: rounding only (measured <= 2e-15 here;
    # the solve's conditioning ~ 1 / sqrt(1e-4) can amplify eps to ~1e-14)
    np.testing.assert_allclose(got, ref, rtol=0, atol=1e-12 * np.abs(ref).max())
    # the loop of the module itself (dense_tail=False) is the same recursion as _plain
    loop = LQTracking(model, lq.w, dense_tail=False)
    assert loop.gains(n).backward_tail == ()
    np.testing.assert_allclose(loop.solve(e), ref, rtol=0, atol=1e-12 * np.abs(ref).max())


@pytest.mark.parametrize("name", sorted(MODELS))
def test_a_trial_shorter_than_the_tail_is_all_chunks_and_matches_dense_least_squares(name: str) -> None:
    model = MODELS[name]()
    w = _weight(model, 1e-4)
    lq = LQTracking(model, w)
    n = 120  # the tails at N = 3000 are 160 .. 487 steps
    gn = lq.gains(n)
    assert gn.backward is None and gn.backward_tail[-1].a == 0 and gn.forward_tail[0].a == 0
    e = _signal(model, n, model.n_outputs, 2)
    g = lifted.lifted_matrix(model, n)
    k = g.shape[1]
    stacked = np.vstack([g, np.sqrt(w) * np.eye(k)])
    ref = np.linalg.lstsq(stacked, np.concatenate([e.ravel(), np.zeros(k)]), rcond=None)[0]
    # two exact solutions of a problem of condition ~1e2 (1 / sqrt(1e-4)): rounding, measured <= 1e-13
    np.testing.assert_allclose(lq.solve(e).ravel(), ref, rtol=0, atol=1e-11 * np.abs(ref).max())


def test_a_tail_too_long_for_chunks_runs_the_loop(monkeypatch: pytest.MonkeyPatch) -> None:
    model = _servo()
    w = _weight(model, 1e-6)
    n = 3000
    e = _signal(model, n, 1, 3)
    ref = LQTracking(model, w).solve(e)
    monkeypatch.setattr(riccati, "CHUNK_ENTRIES", 1000)  # chunks of < MIN_CHUNK steps: refused
    lq = LQTracking(model, w)
    gn = lq.gains(n)
    assert gn.backward_tail == () and gn.forward_tail == ()
    # the loop and the chunks: rounding only, as above
    np.testing.assert_allclose(lq.solve(e), ref, rtol=0, atol=1e-12 * np.abs(ref).max())


def test_chunk_length_is_a_power_of_two_within_the_memory_cap() -> None:
    assert riccati._chunk_length(405, 1) == riccati.CHUNK  # short tail: the longest chunk
    assert riccati._chunk_length(20, 1) == 32  # a tail shorter than a chunk: one (padded) chunk
    steps = riccati._chunk_length(40_000, 1)
    assert steps & (steps - 1) == 0 and riccati.MIN_CHUNK <= steps < riccati.CHUNK
    assert 40_000 * steps <= riccati.CHUNK_ENTRIES < 40_000 * 2 * steps
    assert riccati._chunk_length(10**6, 2) == 0  # would need chunks under MIN_CHUNK steps


def test_the_batched_stationarity_check_finds_the_first_unchanged_step() -> None:
    """``window[j]`` is P after step ``first + j - 1`` (counted from the end); a step is
    stationary when its P differs from the previous one by <= 4 eps of the previous one's size."""
    base = np.eye(2)
    eps = np.finfo(float).eps
    window = [base * (1 + 1e-3), base * (1 + 1e-6), base * (1 + 1e-6 + eps), base * (1 + 1e-6 + 2 * eps)]
    assert riccati._first_stationary(window, first=5) == 6  # window[2] against window[1]
    assert riccati._first_stationary(window[:2], first=5) is None
    # step 0 (P_(N-1) against P_N) never counts, even if unchanged
    assert riccati._first_stationary([base, base, base], first=0) == 1


def test_the_tail_length_agrees_with_the_per_step_check() -> None:
    """The Riccati recursion written out with the per-step criterion of the module docstring:
    the same stationary index up to the last-ulp flutter of P (a few steps; measured: 0 here)."""
    model = _servo()
    w = _weight(model, 1e-6)  # a tail of 183 steps
    n = 2000
    phi, th, c = model.phi, model.input_matrix, model.output_matrix
    ctc = c.T @ c
    p = ctc.copy()
    ref = 0
    for i in range(n - 1, -1, -1):
        r = w + th.T @ p @ th
        k = np.linalg.solve(r, th.T @ p @ phi)
        p_new = ctc + phi.T @ p @ (phi - th @ k)
        p_new = 0.5 * (p_new + p_new.T)
        if i < n - 1 and np.max(np.abs(p_new - p)) <= 4 * np.finfo(float).eps * np.max(np.abs(p)):
            ref = i
            break
        p = p_new
    assert 0 < ref < n - 100
    assert abs(LQTracking(model, w).gains(n).stationary - ref) <= 3
