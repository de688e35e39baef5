"""The iteration matrix ``M = Q (I - L G)`` (or ``I - L Q G``) of one update for the true plant:
as O(N) operators, as a dense matrix for small-N checks, and as a frequency-domain symbol.

``M v`` runs the true model, the law's ``L`` and its ``Q`` (:mod:`ailc_mj.control.base`);
``M^T v`` their transposes. The frequency-domain criterion (``freq_sup``) used for long trials
in the ILC literature is ``sup_w |Q(e^jw) (1 - L(e^jw) G(e^jw))|`` (Q on the input) or
``sup_w |1 - L Q G|`` (Q on the error), with the zero-phase ``Q(e^jw) = |F(e^jw)|^2`` and
``G(e^jw)`` the symbol of the lifted G (``sum_j h_j e^(-jw(j-1))``). For LTI ``L`` and ``Q`` it is
the H-infinity norm of the iteration's symbol: ``< 1`` is sufficient for monotonic convergence
in the limit N -> inf, and it bounds the lower-triangular Toeplitz sigma_max at every N; for
finite N the lifted figures decide (:mod:`ailc_mj.control.certificate`). A law without a
symbol (:meth:`~ailc_mj.control.base.UnfilteredUpdate.learn_symbol`) gets NaN.

MIMO (``U`` (N, m), ``Y`` (N, p)): the same operators on (N, channels) signals; the dense M is
(N m) x (N m) on the row-major flattening (sample-major, as :func:`ailc_mj.model.lifted.lifted_matrix`);
the symbols are matrices, ``G(e^jw) = sum_j H_j e^(-jw (j-1))`` (p x m), and the criterion is
``sup_w sigma_max(Q (I - L G)(e^jw))``.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any, cast

import numpy as np
from numpy.typing import NDArray

from .._types import Array, ComplexArray
from ..model import DiscreteModel, lifted
from .base import LawUpdate
from .filtered import ErrorFilteredUpdate, FilteredUpdate


def iteration_matvec(update: LawUpdate, true: DiscreteModel, v: Array) -> Array:
    """``M v = Q (v - L G v)`` (N,)."""
    return update.filter(v - update.learn(lifted.apply(true, v)))


def iteration_rmatvec(update: LawUpdate, true: DiscreteModel, v: Array) -> Array:
    """``M^T v = (I - G^T L^T) Q^T v`` (N,)."""
    w = update.filter_transpose(v)
    return w - lifted.apply_transpose(true, update.learn_transpose(w))


def iteration_matrix(update: LawUpdate, true: DiscreteModel, n: int) -> Array:
    """The dense M (n x n; MIMO (n m) x (n m), sample-major), column by column. For small-n
    checks and analysis only."""
    if true.siso:
        eye = np.eye(n)
        return np.stack([iteration_matvec(update, true, eye[:, j]) for j in range(n)], axis=1)
    m = true.n_inputs
    eye = np.eye(n * m)
    cols = [iteration_matvec(update, true, eye[:, j].reshape(n, m)).ravel() for j in range(n * m)]
    return np.stack(cols, axis=1)


def gram(update: LawUpdate, true: DiscreteModel) -> Callable[[Array], Array]:
    """``v -> M^T M v``, the symmetric positive semi-definite operator whose top eigenvalue is sigma_max^2."""
    return lambda v: iteration_rmatvec(update, true, iteration_matvec(update, true, v))


def plant_symbol(model: DiscreteModel, w: Array) -> ComplexArray:
    """``G(e^jw) = sum_j h_j e^(-jw (j-1)) = b(q) / a(q)`` at ``q = e^-jw`` (complex, like w).

    ``b`` and ``a`` are the model's lifted-convention numerator and denominator
    (:class:`ailc_mj.model.DiscreteModel`), so ``G(1)`` is the DC gain ``sum_j h_j``.
    """
    x = np.exp(-1j * np.asarray(w, dtype=np.float64))
    num, den = np.asarray(model.numerator)[::-1], np.asarray(model.denominator)[::-1]
    # numpy types polyval() by its coefficients (float64), not by x (complex here)
    return cast(ComplexArray, np.polyval(num, x) / np.polyval(den, x))


def block_symbol(model: DiscreteModel, w: Array) -> ComplexArray:
    """``G(e^jw) = sum_j H_j e^(-jw (j-1))`` (len(w), p, m) complex, for any model.

    ``= e^jw C ((e^jw - 1) I - E)^-1 Theta`` with ``E = Phi - I`` (delta form: at low
    frequency ``e^jw - 1 = 2j sin(w/2) e^(jw/2)`` is small and exact, so nothing cancels).
    inf/nan where the model has a pole on the unit circle at ``w`` (an integrator at w = 0).
    """
    w = np.asarray(w, dtype=np.float64)
    e = model.phi_minus_identity
    assert e is not None
    n = model.order
    zm1 = 2j * np.sin(0.5 * w) * np.exp(0.5j * w)
    a = zm1[:, None, None] * np.eye(n)[None] - e[None]
    with np.errstate(all="ignore"):
        x = np.linalg.solve(a, np.broadcast_to(model.input_matrix.astype(complex), (w.shape[0], n, model.n_inputs)))
    g: ComplexArray = np.exp(1j * w)[:, None, None] * (model.output_matrix @ x)
    return g


def _learn_symbol(update: object, w: Array, n: int | None = None) -> ComplexArray | None:
    """``L(e^jw)`` of a law's update that knows its symbol (:meth:`UnfilteredUpdate.learn_symbol`); else None.
    ``n`` reaches the norm-optimal updates, whose relative weight depends on N."""
    symbol = getattr(update, "learn_symbol", None)
    if symbol is None:
        return None
    out: ComplexArray = symbol(w, n) if hasattr(update, "weight") else symbol(w)
    return out


def iteration_symbol(update: LawUpdate, true: DiscreteModel, w: Array, n: int | None = None) -> ComplexArray | None:
    """The symbol of M at ``e^jw``: ``Q (1 - L G)`` or ``1 - L Q G``, ``Q = |F|^2``; None if unknown.

    SISO: (len(w),) complex; MIMO: (len(w), m, m) complex."""
    w = np.asarray(w, dtype=np.float64)
    if not true.siso:
        eye = np.eye(true.n_inputs)[None]
        if isinstance(update, (FilteredUpdate, ErrorFilteredUpdate)):
            inner = _learn_symbol(update.inner, w, n)
            if inner is None:
                return None
            import scipy.signal  # lazily: 0.4-1.4 s to import, and most runs never need it

            _, h = scipy.signal.sosfreqz(update.q.sos, worN=w)
            q = (np.abs(h) ** 2)[:, None, None]  # the same filter on every channel
            lg = inner @ block_symbol(true, w)
            m: ComplexArray = q * (eye - lg) if isinstance(update, FilteredUpdate) else eye - q * lg
            return m
        inner = _learn_symbol(update, w, n)
        return None if inner is None else eye - inner @ block_symbol(true, w)
    g = plant_symbol(true, w)
    if isinstance(update, (FilteredUpdate, ErrorFilteredUpdate)):
        inner = _learn_symbol(update.inner, w, n)
        if inner is None:
            return None
        import scipy.signal  # lazily: 0.4-1.4 s to import, and most runs never need it

        _, h = scipy.signal.sosfreqz(update.q.sos, worN=w)
        q = np.abs(h) ** 2
        sym: ComplexArray = q * (1.0 - inner * g) if isinstance(update, FilteredUpdate) else 1.0 - inner * q * g
        return sym
    inner = _learn_symbol(update, w, n)
    return None if inner is None else 1.0 - inner * g


def sigma_max_batch(a: NDArray[np.inexact[Any]]) -> Array:
    """Largest singular value of each (p x m) matrix of ``a`` (K, p, m) (real or complex).

    One column or row: its 2-norm. Two: the larger eigenvalue of the 2 x 2 Hermitian Gram
    matrix ``[[g11, g12], [conj(g12), g22]]``, ``(g11 + g22) / 2 + sqrt(((g11 - g22) / 2)^2 + |g12|^2)``
    (a sum of squares under the root: no cancellation, relative accuracy a few eps).
    Else LAPACK's batched SVD.
    """
    a = np.asarray(a)
    if a.shape[1] == 1 or a.shape[2] == 1:
        norm: Array = np.sqrt(np.sum(np.abs(a) ** 2, axis=(1, 2)))
        return norm
    if a.shape[2] > a.shape[1]:
        a = np.swapaxes(a, 1, 2)
    if a.shape[2] == 2:
        x, y = a[:, :, 0], a[:, :, 1]
        g11 = np.sum(np.abs(x) ** 2, axis=1)
        g22 = np.sum(np.abs(y) ** 2, axis=1)
        g12 = np.abs(np.sum(np.conj(x) * y, axis=1))
        half = 0.5 * (g11 - g22)
        top: Array = np.sqrt(0.5 * (g11 + g22) + np.hypot(half, g12))
        return top
    return cast(Array, np.linalg.svd(a, compute_uv=False)[:, 0])  # singular values: real; numpy types them floating


def _magnitude(update: LawUpdate, true: DiscreteModel, w: Array, n: int | None) -> Array | None:
    """``|M(e^jw)|`` (SISO) or ``sigma_max(M(e^jw))`` (MIMO) on the frequencies ``w``; None: no symbol."""
    vals = iteration_symbol(update, true, w, n)
    if vals is None:
        return None
    if true.siso:
        return np.abs(vals)
    with np.errstate(all="ignore"):
        out = sigma_max_batch(np.nan_to_num(vals, nan=np.inf))
    out[~np.all(np.isfinite(vals), axis=(1, 2))] = np.inf
    return out


def _criterion_grid(points: int) -> Array:
    uniform = np.linspace(0.0, np.pi, points)
    near = np.logspace(-8.0, -1.0, 64) * np.pi
    return np.unique(np.concatenate([uniform, near, np.pi - near]))


_GRIDS: dict[int, Array] = {}


def frequency_criterion(update: LawUpdate, true: DiscreteModel, *, points: int = 512, n: int | None = None) -> float:
    """``sup_w |M(e^jw)|`` (MIMO: ``sup_w sigma_max(M(e^jw))``) over [0, pi] (see the module
    docstring); NaN if the law has no symbol. ``n``: the trial length, for a relative weight.

    A grid of ``points`` uniform frequencies plus 64 log-spaced ones near 0 and near pi (where
    the resonance and the sampling zero put narrow peaks), then the three largest grid
    values refined by four zooms of 17 points between their neighbours (the bracket shrinks
    8-fold per zoom). A maximum over samples: a lower estimate of the sup. Where the plant
    has a pole on the unit circle (an integrator at w = 0) the symbols are inf there and M's
    is their limit: such a grid point is moved by 1e-9 rad into the band.
    """
    grid = _GRIDS.get(points)
    if grid is None:
        grid = _GRIDS[points] = _criterion_grid(points)
    with np.errstate(all="ignore"):
        mag = _magnitude(update, true, grid, n)
    if mag is None:
        return math.nan
    bad = ~np.isfinite(mag)
    if np.any(bad):
        grid = grid.copy()
        grid[bad] = np.clip(grid[bad], 1e-9, np.pi - 1e-9)
        with np.errstate(all="ignore"):
            again = _magnitude(update, true, grid[bad], n)
        assert again is not None
        mag = mag.copy()
        mag[bad] = again
    if not np.all(np.isfinite(mag)):
        return math.inf
    top = np.argsort(mag)[::-1][:3]
    lo = grid[np.maximum(top - 1, 0)]
    hi = grid[np.minimum(top + 1, grid.size - 1)]
    best = float(mag[top[0]])
    t = np.linspace(0.0, 1.0, 17)
    for _ in range(4):
        x = lo[:, None] + (hi - lo)[:, None] * t[None, :]
        with np.errstate(all="ignore"):
            ym = _magnitude(update, true, x.ravel(), n)
        assert ym is not None
        y = ym.reshape(x.shape)
        j = np.argmax(y, axis=1)
        best = max(best, float(np.max(y)))
        rows = np.arange(x.shape[0])
        lo, hi = x[rows, np.maximum(j - 1, 0)], x[rows, np.minimum(j + 1, 16)]
    return best


__all__ = [
    "block_symbol",
    "frequency_criterion",
    "gram",
    "iteration_matrix",
    "iteration_matvec",
    "iteration_rmatvec",
    "iteration_symbol",
    "plant_symbol",
    "sigma_max_batch",
]
