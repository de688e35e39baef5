"""Discretization in delta form: ``exp(M dt) - I`` without the identity, its Taylor truncation,
MuJoCo's RK4 map, and exact parameter derivatives by Van Loan's block identity (eqs. 3-4).

Every discretization comes from one block matrix: with ``M = [[A, B], [0, 0]]`` the map
``f(M) - I = [[Phi - I, Theta], [0, 0]]`` (B (n,) or (n x m)), where ``f`` is

- ``"zoh"`` (default): the matrix exponential of ``M dt``, the exact zero-order-hold model;
- ``"taylor"``: the exponential's Taylor series of ``M dt`` truncated after the ``order``-th
  power, ``Phi = sum_{j=0..l} (A dt)^j / j!``, ``Theta = sum_{j=1..l} dt^j A^(j-1) B / j!``
  (the paper's printed closed forms for l = 2 contain slips; this is the series itself);
- ``"rk4"``: MuJoCo's own map for its RK4 integrator with the control held over the period:
  one classical RK4 step of ``x' = A x + B u`` (u constant) is exactly the degree-4 Taylor
  polynomial ``P4(M h)`` at the timestep ``h``, and the period is its ``dt / h``-th power
  (FINDINGS 2 of issue 11: this reproduces the MuJoCo plant to 4e-16..4e-14 where the exact
  ZOH is off by up to 4e-6, RK4's own truncation error).

Exact sensitivities ``dPhi/dP`` and ``dTheta/dP`` come from the same ``f``: for any matrix
power series or polynomial, ``f([[X, E], [0, X]])`` carries ``f(X)`` on its diagonal blocks and
the directional derivative of ``f`` at ``X`` along ``E`` in its upper-right block (Van Loan's
identity), so every discretization is differentiated exactly, not by finite differences.

All are computed as ``f - I`` directly (:func:`expm_minus_identity`, :func:`power_minus_identity`):
on a fine grid ``Phi - I`` is of order ``A dt`` and would lose most of its digits if it were
taken as ``Phi`` minus the identity (:mod:`ailc_mj.model.statespace` says why that matters).
"""

from __future__ import annotations

import math
from typing import Literal

import numpy as np

from .._choices import MIN_TAYLOR_ORDER, Discretization, names
from .._types import Array

DISCRETIZATIONS: tuple[str, ...] = names(Discretization)
"""The config's discretizations (:mod:`ailc_mj._choices`)."""

Method = Literal["zoh", "taylor", "rk4"]
"""A model family's discretizations: the config's and ``"rk4"`` (needs the plant's timestep)."""
METHODS: tuple[str, ...] = ("zoh", "taylor", "rk4")

RK4_ORDER = 4
"""The Taylor degree of one classical RK4 step of a linear system."""


def expm_minus_identity(x: Array) -> Array:
    """``exp(x) - I`` of a small square matrix, computed without ever forming ``exp(x)``.

    Scaling and squaring in delta form: with ``|x / 2^s|_1 <= 1/8``, the Taylor series
    *without its identity term*, ``sum_(j=1..12) y^j / j!`` (truncation below
    ``(1/8)^13 / 13! < 1e-20`` relative), then ``s`` exact doublings
    ``D(2t) = 2 D(t) + D(t)^2``. On a fine grid ``exp(A dt) - I`` is of order ``A dt``: this
    keeps its relative precision, where ``expm(x) - I`` would lose ``eps / |A dt|`` of it to
    the rounding of the entries near 1. No LAPACK call: for the 3 x 3 and 6 x 6 matrices here
    it is as accurate as ``scipy.linalg.expm`` (tested) and does not go through threaded
    BLAS (README, "Performance").
    """
    return _scaled_series(x, _squarings(x))


def _squarings(x: Array) -> int:
    """The doublings ``s`` that bring ``|x / 2^s|_1`` to at most 1/8."""
    norm = float(np.max(np.sum(np.abs(x), axis=0)))
    return max(0, math.ceil(math.log2(norm * 8.0))) if norm > 0.125 else 0


def _scaled_series(x: Array, s: int) -> Array:
    """``exp(x) - I`` with ``s`` doublings (:func:`expm_minus_identity`), for one matrix or a
    stack of them (the same operations on each: matmul multiplies a stack slice by slice)."""
    y = x / (2.0**s)
    # Horner: y (I + y/2 (I + y/3 (... (I + y/12)))) = sum_(j=1..12) y^j / j!
    eye = np.eye(x.shape[-1])
    acc = eye + y / 12.0
    for j in range(11, 1, -1):
        acc = eye + (y @ acc) / j
    out = y @ acc
    for _ in range(s):
        out = 2.0 * out + out @ out
    return out


def _expm_minus_identity_stack(xs: Array) -> Array:
    """:func:`expm_minus_identity` of each matrix of ``xs`` (K x s x s), the same values.

    When all K matrices take the same number of squarings (the Van Loan blocks of one model:
    their norm is set by the model's own block), the K series and squarings run as stacked
    products, the same operations on each matrix (numpy's matmul multiplies a stack slice by
    slice with the same kernel), in one pass of Python instead of K; else one by one.
    """
    squarings = {_squarings(x) for x in xs}
    if len(squarings) != 1:
        return np.stack([expm_minus_identity(x) for x in xs])
    return _scaled_series(xs, squarings.pop())


def power_minus_identity(d: Array, k: int) -> Array:
    """``(I + d)^k - I`` for ``k >= 1`` by binary powering in delta form,
    ``D_(a+b) = D_a + D_b + D_a D_b``: the identity is never added to the small ``d``."""
    if k < 1:
        raise ValueError(f"the power must be >= 1, got {k}")
    result: Array | None = None
    base = d
    while k:
        if k & 1:
            result = base if result is None else result + base + result @ base
        k >>= 1
        if k:
            base = 2.0 * base + base @ base
    assert result is not None
    return result


def series_minus_identity(x: Array, method: Method, order: int, substeps: int = 1) -> Array:
    """``f(x) - I`` for the chosen discretization: ``expm(x) - I``, the Taylor polynomial of
    degree ``order`` without its constant term, or (``"rk4"``) the degree-4 Taylor polynomial
    composed ``substeps`` times (``x`` is then ``M h``, h the timestep)."""
    if method == "zoh":
        return expm_minus_identity(x)
    out = np.zeros_like(x)
    term = np.eye(x.shape[0])
    for j in range(1, (RK4_ORDER if method == "rk4" else order) + 1):
        term = term @ x / j
        out = out + term
    if method == "rk4" and substeps != 1:
        return power_minus_identity(out, substeps)
    return out


def check_discretization(dt: float, method: str, order: int) -> None:
    """Refuse a period, method or Taylor order that gives no usable discrete model."""
    if not (math.isfinite(dt) and dt > 0.0):
        raise ValueError(f"dt must be a positive number of seconds, got {dt}")
    if method not in DISCRETIZATIONS:
        raise ValueError(f"discretization must be one of {DISCRETIZATIONS}, got {method!r}")
    if method == "taylor" and not (isinstance(order, int) and order >= MIN_TAYLOR_ORDER):
        raise ValueError(
            f"taylor_order must be an integer >= {MIN_TAYLOR_ORDER} (order 1 gives C Theta = 0, a singular G), "
            f"got {order!r}"
        )


def rk4_substeps(dt: float, timestep: float | None) -> int:
    """``dt / timestep`` as a whole number of MuJoCo steps per control period, or a ValueError."""
    if timestep is None:
        raise ValueError("discretization 'rk4' needs the plant's MuJoCo timestep (the family has none)")
    if not (math.isfinite(timestep) and timestep > 0.0):
        raise ValueError(f"timestep must be a positive number of seconds, got {timestep}")
    sub = round(dt / timestep)
    if sub < 1 or abs(sub * timestep - dt) > 1e-9 * dt:
        raise ValueError(f"dt must be a whole multiple of the timestep {timestep} s for 'rk4', got dt = {dt}")
    return int(sub)


def _step_and_substeps(dt: float, method: str, order: int, timestep: float | None) -> tuple[float, int]:
    """The block matrix's scale (dt, or the timestep for rk4) and the number of compositions."""
    if method == "rk4":
        if not (math.isfinite(dt) and dt > 0.0):
            raise ValueError(f"dt must be a positive number of seconds, got {dt}")
        sub = rk4_substeps(dt, timestep)
        assert timestep is not None  # rk4_substeps refuses None
        return float(timestep), sub
    if method not in METHODS:
        raise ValueError(f"discretization must be one of {METHODS}, got {method!r}")
    check_discretization(dt, method, order)
    return dt, 1


def augment(a: Array, b: Array) -> Array:
    """``M = [[A, B], [0, 0]]`` ((n+m) x (n+m)) of ``A`` (n x n) and ``B`` ((n,) or (n x m))."""
    n = a.shape[0]
    dtype = np.result_type(a, b)  # float64, or complex for complex-step checks
    if b.ndim == 1:
        m = np.zeros((n + 1, n + 1), dtype=dtype)
        m[:n, :n] = a
        m[:n, n] = b
        return m
    k = b.shape[1]
    m = np.zeros((n + k, n + k), dtype=dtype)
    m[:n, :n] = a
    m[:n, n:] = b
    return m


def _theta(f: Array, n: int, b: Array) -> Array:
    return f[:n, n].copy() if b.ndim == 1 else f[:n, n:].copy()


def discretize_delta(
    a: Array, b: Array, dt: float, method: Method, order: int, *, timestep: float | None = None
) -> tuple[Array, Array]:
    """``(Phi - I, Theta)`` ((n x n), shaped as ``b``) of ``x' = A x + B u`` at period ``dt`` (s).

    ``timestep`` (s) is MuJoCo's, for ``"rk4"`` (dt must be a whole multiple of it)."""
    h, sub = _step_and_substeps(dt, method, order, timestep)
    n = a.shape[0]
    f = series_minus_identity(augment(a, b) * h, method, order, sub)
    return f[:n, :n].copy(), _theta(f, n, b)


def discretize_delta_with_derivatives(
    a: Array,
    b: Array,
    da: Array,
    dt: float,
    method: Method,
    order: int,
    *,
    db: Array | None = None,
    timestep: float | None = None,
) -> tuple[Array, Array, Array, Array]:
    """``(Phi - I, Theta, dPhi/dP, dTheta/dP)`` for ``dA/dP`` = ``da`` (np x n x n) and
    ``dB/dP`` = ``db`` (np copies of ``b``; None: B does not depend on P).

    One Van Loan block ``f([[M, E_p], [0, M]] h)`` per parameter ``p``, ``E_p = [[dA/dP_p,
    dB/dP_p], [0, 0]]``: its diagonal block is ``f(M h) - I``, its upper-right block the exact
    derivative of ``f(M h)`` along ``E_p h``. Shapes: (n x n), as b, (np x n x n), (np, *b.shape).
    """
    h, sub = _step_and_substeps(dt, method, order, timestep)
    n = a.shape[0]
    m = augment(a, b)
    s = m.shape[0]
    npar = da.shape[0]
    dphi = np.empty((npar, n, n), dtype=m.dtype)
    dtheta = np.empty((npar, *b.shape), dtype=m.dtype)
    if npar == 0:
        raise ValueError("da must hold at least one parameter's dA/dP, got none")
    # the npar Van Loan blocks [[M, E_p], [0, M]] h, stacked
    bigs = np.zeros((npar, 2 * s, 2 * s), dtype=m.dtype)
    bigs[:, :s, :s] = m
    bigs[:, s:, s:] = m
    bigs[:, :n, s : s + n] = da
    if db is not None:
        for p in range(npar):
            bigs[p, :n, 2 * s - (s - n) :] = db[p][:, None] if b.ndim == 1 else db[p]
    bigs *= h
    if method == "zoh":
        fbs = _expm_minus_identity_stack(bigs)
    else:
        fbs = np.stack([series_minus_identity(big, method, order, sub) for big in bigs])
    for p in range(npar):
        fb = fbs[p]
        dphi[p] = fb[:n, s : s + n]
        dtheta[p] = fb[:n, s + n] if b.ndim == 1 else fb[:n, s + n :]
    f = fbs[-1][:s, :s]
    return f[:n, :n].copy(), _theta(f, n, b), dphi, dtheta


__all__ = [
    "DISCRETIZATIONS",
    "METHODS",
    "Method",
    "augment",
    "check_discretization",
    "discretize_delta",
    "discretize_delta_with_derivatives",
    "expm_minus_identity",
    "power_minus_identity",
    "rk4_substeps",
    "series_minus_identity",
]
