"""The cases of the certificate (:mod:`ailc_mj.control.certificate`, numbered as in its docstring):
each bounds rho and sigma_max of one kind of update, from its structure where it has one."""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np
import scipy.linalg

from .._types import Array
from ..model import DiscreteModel, lifted
from .base import LawUpdate, UnfilteredUpdate
from .bounds import (
    EPS,
    ROUNDING_MARGIN,
    Bounds,
    Options,
    Ritz,
    down,
    lanczos,
    mode,
    norm2,
    probabilistic,
    refine_sigma,
    sigma_estimate,
    toeplitz_norm_bound,
    unit,
    up,
)
from .filtered import FilteredUpdate
from .iteration import gram, iteration_matrix, iteration_matvec, iteration_rmatvec
from .norm_optimal import NORM_OPTIMAL_UPDATES


def toeplitz_case(update: LawUpdate, true: DiscreteModel, rho: float, o: Options) -> Bounds:
    n = o.n
    with np.errstate(all="ignore"):
        m = iteration_matvec(update, true, unit(n))
    finite = np.isfinite(m)
    if not np.all(finite):
        low = float(np.max(np.abs(m[finite]))) if np.any(finite) else math.inf
        return Bounds(rho, rho, low, math.inf, math.inf, 0.0, "toeplitz")
    upper = toeplitz_norm_bound(m)
    lower = max(abs(float(m[0])), norm2(m))
    # the law's own O(N) operators: at N = 1e4 one M^T M product costs 0.2 ms, four FFTs of 2N 0.8 ms
    op = gram(update, true)
    if n <= o.dense_limit:  # cheap: the dense Toeplitz matrix and its SVD
        return _dense_sigma(scipy.linalg.toeplitz(m, np.zeros(n)), rho, "toeplitz")
    point = sigma_estimate(op, lambda: mode(np.fft.rfft(m, 2 * n), n), lower, upper, o)
    b = Bounds(down(rho), up(rho), down(point), upper, point, 0.0, "toeplitz")
    return refine_sigma(b, op, o, rho_exact=True)


def _one_way_impulse(q: Any, n: int, scale: float = 1.0) -> Array:
    """``f_d scale^-d`` (n,): impulse response of the one-way filter F evaluated at ``scale z``."""
    sos = np.array(q.sos, dtype=np.float64)
    if scale != 1.0:
        sos[:, 1] /= scale
        sos[:, 2] /= scale**2
        sos[:, 4] /= scale
        sos[:, 5] /= scale**2
    import scipy.signal  # lazily: 0.4-1.4 s to import, and most runs never need it

    f: Array = scipy.signal.sosfilt(sos, unit(n))
    return f


def _weights(n: int, r_min: float) -> Array:
    """Candidate similarity weights b in (r_min, 1]: 1 - b log-spaced from 1e-6 to 1 - r_min."""
    top = max(1e-6, min(0.5, 0.999 * (1.0 - r_min)))
    return 1.0 - np.logspace(-6.0, math.log10(top), 12)


def _weighted_product_bound(f_of: Callable[[float], Array], fs: Array, n: int, r_min: float) -> float:
    """``min_b ||T(f_d b^-d)|| ||T((fs)_d b^d)||``, a bound on rho(F^T (F S)) over the weight grid."""
    d = np.arange(n, dtype=np.float64)
    best = math.inf
    for b in _weights(n, r_min):
        with np.errstate(under="ignore"):
            val = toeplitz_norm_bound(f_of(b)) * toeplitz_norm_bound(fs * np.exp(d * math.log(b)))
        best = min(best, val)
    return best


def _filter_pole_radius(q: Any) -> float:
    import scipy.signal  # lazily: 0.4-1.4 s to import, and most runs never need it

    return float(np.max(np.abs(scipy.signal.sos2zpk(q.sos)[1])))


def filtered_toeplitz_case(update: Any, true: DiscreteModel, o: Options) -> Bounds:
    n = o.n
    q = update.q
    with np.errstate(all="ignore"):
        m = iteration_matvec(update.inner, true, unit(n))
    if not np.all(np.isfinite(m)):
        return generic_case(update, true, None, o)
    f = _one_way_impulse(q, n)
    import scipy.signal  # lazily: 0.4-1.4 s to import, and most runs never need it

    fs = scipy.signal.sosfilt(q.sos, m)
    cf = toeplitz_norm_bound(f)
    sigma_upper = min(cf * toeplitz_norm_bound(fs), cf * cf * toeplitz_norm_bound(m))
    rho_upper = sigma_upper
    if sigma_upper >= 1.0:  # else rho <= sigma_max < 1 decides already
        r_f = _filter_pole_radius(q)
        rho_upper = min(sigma_upper, _weighted_product_bound(lambda b: _one_way_impulse(q, n, b), fs, n, r_f))
    if n <= o.dense_limit:  # cheap: M = F^T T(fs) from two dense Toeplitz matrices
        fm = scipy.linalg.toeplitz(f, np.zeros(n)).T @ scipy.linalg.toeplitz(fs, np.zeros(n))
        d = _dense_sigma(fm, None, "filtered-toeplitz")
        return Bounds(0.0, min(rho_upper, d.rho_upper), d.sigma_lower, d.sigma_upper, d.sigma_point, 0.0, d.method)
    op = gram(update, true)
    spec = np.fft.rfft(f, 2 * n) * np.fft.rfft(fs, 2 * n)
    point = sigma_estimate(op, lambda: mode(spec, n), 0.0, sigma_upper, o)
    b = Bounds(0.0, rho_upper, down(point), sigma_upper, point, 0.0, "filtered-toeplitz")
    return refine_sigma(b, op, o)


def norm_optimal_case(update: Any, true: DiscreteModel, o: Options) -> Bounds:
    """Case 3 of the module docstring; ``update`` is the norm-optimal update or Q (zero padding) after it."""
    n = o.n
    filtered = not isinstance(update, NORM_OPTIMAL_UPDATES)
    no = update.inner if filtered else update
    model, w, lam = no.model, float(no.weight(n)), float(no.lam)
    e0 = unit(n)
    with np.errstate(all="ignore"):
        ghat_inv = lifted.solve(model, e0)
        delta = lifted.apply(model, e0) - lifted.apply(true, e0)
    exact = not np.any(delta)
    inv_bound = toeplitz_norm_bound(ghat_inv)
    s_lo = 1.0 / inv_bound if inv_bound > 0.0 else 0.0
    s_lo = down(s_lo)
    m0_upper = w / (s_lo * s_lo + w)
    l_upper = 1.0 / (2.0 * math.sqrt(w)) if s_lo <= math.sqrt(w) else s_lo / (s_lo * s_lo + w)
    e_upper = 0.0 if exact else l_upper * toeplitz_norm_bound(delta)
    q_norm = toeplitz_norm_bound(_one_way_impulse(update.q, n)) ** 2 if filtered else 1.0
    # M = Q (lam I + (1 - lam) (M0 + L0 (Ghat - G))), L0 the law without its factor (1 - lam)
    sigma_upper = up(q_norm * (lam + (1.0 - lam) * (m0_upper + e_upper)))
    op = gram(update, true)
    # the top singular vector of M0 is the bottom one of Ghat, near the Nyquist frequency
    nyq = np.cos(np.pi * np.arange(n)) * np.sin(np.pi * (np.arange(n) + 1) / (n + 1))
    lower = 0.0
    if not filtered:
        # ||M|| >= ||M0|| - ||E||, ||M0|| >= w / (s_hi^2 + w) with s_hi >= sigma_min(Ghat): a Ritz
        # value theta of Ghat^-T Ghat^-1 (O(N) products) is <= 1 / sigma_min^2
        # (not for a non-minimum-phase model: its inverse grows like |z|^N; 0 stays a valid bound)
        r_inv = _inverse_ritz(lambda v: lifted.solve_transpose(model, lifted.solve(model, v)), nyq, model)
        if math.isfinite(r_inv.theta) and r_inv.theta > 0.0:
            s_hi = up(1.0 / math.sqrt(r_inv.theta))
            lower = lam + (1.0 - lam) * (w / (s_hi * s_hi + w) - e_upper)

    # Lanczos only where the structure leaves a gap (the top singular values cluster near 1,
    # where it converges slowly, and each product is a Riccati pass)
    def start() -> Array:
        return nyq if not filtered else mode(np.fft.rfft(_one_way_impulse(update.q, n), 2 * n), n)

    point = lower = sigma_estimate(op, start, max(lower, 0.0), sigma_upper, o)
    symmetric = exact and not filtered  # M = M0: rho = sigma_max
    b = Bounds(down(lower) if symmetric else 0.0, sigma_upper, down(lower), sigma_upper, point, 0.0, "norm-optimal")
    return refine_sigma(b, op, o, rho_follows=symmetric)


def _inverse_ritz(op: Callable[[Array], Array], start: Array, model: DiscreteModel) -> Ritz:
    """The largest Ritz value of ``Ghat^-T Ghat^-1`` (20 steps), or 0 where it is no use: a
    non-minimum-phase model (``Ghat^-1`` grows like ``|z|^N``) or a breakdown in the tridiagonal
    eigensolver on overflowing values."""
    if not lifted.is_minimum_phase(model):
        return Ritz(0.0, 0, False)
    try:
        with np.errstate(all="ignore"):
            return lanczos(op, start, max_steps=20, rtol=1e-10)
    except np.linalg.LinAlgError:
        return Ritz(0.0, 0, False)


def generic_case(update: LawUpdate, true: DiscreteModel, rho: float | None, o: Options) -> Bounds:
    n = o.n
    if n <= o.dense_limit:
        with np.errstate(all="ignore"):
            return _dense_sigma(iteration_matrix(update, true, n), rho, "dense")
    with np.errstate(all="ignore"):
        lo, hi = probabilistic(gram(update, true), o, target=1.0)
    prob = o.failure_probability
    if rho is not None:
        return Bounds(down(rho), up(rho), lo, hi, lo, prob, "lanczos")
    rho_upper = hi
    weighted = _odd_padding_weight(update, true, n) if hi >= 1.0 else None  # hi < 1: rho <= hi decides
    if weighted is not None:
        rho_upper = min(rho_upper, _weighted_probabilistic(update, true, weighted, o))
    return Bounds(0.0, rho_upper, lo, hi, lo, prob, "lanczos")


def _dense_sigma(mat: Array, rho: float | None, method: str) -> Bounds:
    """sigma_max from the SVD of the dense M (backward stable: exact to ``10 n eps`` plus the
    margin); rho exact if given, else bounded above from the dense M."""
    n = mat.shape[0]
    if not np.all(np.isfinite(mat)):
        r = math.inf if rho is None else rho
        return Bounds(0.0 if rho is None else rho, r, math.inf, math.inf, math.inf, 0.0, method)
    sigma = float(np.linalg.norm(mat, 2))
    margin = ROUNDING_MARGIN + 10.0 * n * EPS
    s_lo, s_hi = sigma * (1.0 - margin), sigma * (1.0 + margin)
    if rho is not None:
        return Bounds(down(rho), up(rho), s_lo, s_hi, sigma, 0.0, method)
    return Bounds(0.0, min(s_hi, _dense_rho_upper(mat) * (1.0 + margin)), s_lo, s_hi, sigma, 0.0, method)


def _dense_rho_upper(mat: Array) -> float:
    """``min(min_b ||D M D^-1||_2, ||M^(2^j)||_2^(2^-j))``: upper bounds on rho from the dense M."""
    n = mat.shape[0]
    best = float(np.linalg.norm(mat, 2))
    idx = np.arange(n, dtype=np.float64)
    for b in 1.0 - np.logspace(-4.0, math.log10(0.5), 8):
        if n * -math.log(b) > 600.0:
            continue
        s = np.exp(idx * math.log(b))
        best = min(best, float(np.linalg.norm(s[:, None] * mat / s[None, :], 2)))
    p = mat
    for j in range(1, 6):
        p = p @ p
        if not np.all(np.isfinite(p)):
            break
        best = min(best, float(np.linalg.norm(p, 2)) ** (0.5**j))
    return best


def _odd_padding_weight(update: LawUpdate, true: DiscreteModel, n: int) -> float | None:
    """The similarity weight b of the zero-padded analogue, for an odd-padded Q on the input; else None."""
    if not isinstance(update, FilteredUpdate) or not is_toeplitz(update.inner):
        return None
    q = update.q
    with np.errstate(all="ignore"):
        m = iteration_matvec(update.inner, true, unit(n))
    if not np.all(np.isfinite(m)):
        return None
    import scipy.signal  # lazily: 0.4-1.4 s to import, and most runs never need it

    fs = scipy.signal.sosfilt(q.sos, m)
    d = np.arange(n, dtype=np.float64)
    r_f = _filter_pole_radius(q)
    best, arg = math.inf, None
    for b in _weights(n, r_f):
        if n * -math.log(b) > 600.0:  # D^-1 would overflow
            continue
        with np.errstate(under="ignore"):
            val = toeplitz_norm_bound(_one_way_impulse(q, n, b)) * toeplitz_norm_bound(fs * np.exp(d * math.log(b)))
        if val < best:
            best, arg = val, float(b)
    return arg


def _weighted_probabilistic(update: LawUpdate, true: DiscreteModel, b: float, o: Options) -> float:
    """Probabilistic upper bound on ``||D M D^-1||``, ``D = diag(b^i)``: an upper bound on rho(M)."""
    idx = np.arange(o.n, dtype=np.float64)
    s = np.exp(idx * math.log(b))

    def op(v: Array) -> Array:
        x = iteration_matvec(update, true, v / s) * s
        return iteration_rmatvec(update, true, x * s) / s

    with np.errstate(all="ignore"):
        return probabilistic(op, o)[1]


def is_toeplitz(update: object) -> bool:
    """Is ``M = I - L G`` lower-triangular Toeplitz (case 1 of :mod:`ailc_mj.control.certificate`)?"""
    return isinstance(update, UnfilteredUpdate) and update.lower_toeplitz


__all__ = ["filtered_toeplitz_case", "generic_case", "is_toeplitz", "norm_optimal_case", "toeplitz_case"]
