"""An exact, fast discrete-time state-space engine (MIMO), in delta form.

The system, sample by sample (``i = 0 .. N-1``)::

    x(i+1) = x(i) + E x(i) + B u(i),      y(i) = C x(i) + D u(i)

with ``n`` states, ``m`` inputs and ``p`` outputs; ``E = Phi - I`` (n x n), ``B`` (n x m),
``C`` (p x n), ``D`` (p x m). Inputs are ``(N x m)``, outputs ``(N x p)``.

Why the delta form. On a fine grid ``Phi = exp(A dt)`` is ``I + A dt + ...``: stored in
double, its entries near 1 carry an absolute rounding of about ``eps``, a *relative* error
of ``eps / |A dt|`` in the dynamics, and that fixed error accumulates coherently over the
trial (about ``N eps`` relative: 1e-12 at dt = 1e-4, N = 1e5 for the paper's plant). The
transfer-function form is worse still (its denominator tends to ``(1 - q^-1)^n``). Keeping
``E = Phi - I`` itself, computed without forming ``Phi`` (:func:`ailc_mj.model.expm.expm_minus_identity`),
removes that error; what remains is the rounding of each operation, which does not add up
coherently.

Why blocked. A per-sample Python loop is far too slow for N up to 1e6, and no compiled
routine runs a recursion in delta form. So the recursion is evaluated in blocks of ``L``
samples, with BLAS matrix products doing all blocks at once. For block ``j`` (samples
``jL .. jL+L-1``, start state ``s_j = x(jL)``) and ``r = 0 .. L-1``::

    y(jL + r) = C Phi^r s_j + D u(jL+r) + sum_(l<r) C Phi^(r-1-l) B u(jL+l)
    s_(j+1)   = s_j + (Phi^L - I) s_j + sum_(l<L) Phi^(L-1-l) B u(jL+l)

The second line is again a delta-form recursion, one step per block, with ``E_L = Phi^L - I``,
input matrix ``I`` and the block sums ``f_j`` as inputs (one matrix product). It is solved
by the same algorithm, level after level, until one block is left: ``O(log_L N)`` levels,
``O(N L (m p + ...))`` flops, and never a per-sample loop. The powers
``P_r = Phi^r - I`` (r = 0 .. L) are built by doubling in delta form,
``P_(a+b) = P_a + P_b + P_a P_b``, so every level keeps the relative precision of ``E``.
The within-block convolution is a lower-triangular block-Toeplitz matrix of the Markov
parameters ``H_0 = D``, ``H_k = C Phi^(k-1) B = C B + C P_(k-1) B``.

The adjoint (the transpose of the lifted matrix) is the transposed system
``(E^T, C^T, B^T, D^T)`` run backwards in time (:meth:`StateSpace.transpose`), and the
inverse system (``D`` square and invertible) is another state-space system
(:meth:`StateSpace.inverse`): both run on the same engine. A caveat for the inverse: when
its Markov parameters are large and alternate (a zero near -1, as the sampling zero of a
relative-degree-2 plant; ``D`` small), a block's convolution sums large terms that cancel,
and the blocked evaluation loses about ``L`` times more than a sequential recursion
(measured 30 to 100 times on the slider), so :meth:`ailc_mj.model.DiscreteModel.solve` uses a
factorized sequential form instead.

Products are cut into row chunks small enough for OpenBLAS to run them on one thread (see
``_SINGLE_THREAD_FLOPS``): on a loaded machine its threads cost far more than they gain.
"""

from __future__ import annotations

import threading
from collections import OrderedDict
from dataclasses import dataclass, field
from functools import cached_property
from typing import cast

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._types import Array

BLOCK = 32
"""Block length ``L`` of every level (a compromise between flops, ~L per sample, and levels)."""


def powers_minus_identity(e: Array, count: int) -> Array:
    """``P_r = (I + e)^r - I`` for ``r = 0 .. count`` ((count+1) x n x n), by doubling.

    ``P_(k+j) = P_k + P_j + P_k P_j`` in delta form: the small quantities are never added
    to the identity, so each ``P_r`` carries the relative precision of ``e``.
    """
    n = e.shape[0]
    out = np.empty((count + 1, n, n))
    out[0] = 0.0
    if count >= 1:
        out[1] = e
    k = 1
    while k < count:
        j = min(k, count - k)
        pk = out[k]
        out[k + 1 : k + j + 1] = pk + out[1 : j + 1] + pk @ out[1 : j + 1]
        k += j
    return out


_SINGLE_THREAD_FLOPS = 262_144
"""Largest ``rows x inner x cols`` of one product: OpenBLAS runs a GEMM on one thread up to
``SMP_THRESHOLD_MIN * GEMM_MULTITHREAD_THRESHOLD = 65536 * 4`` multiply-adds. Above it, it
spawns threads, which on a loaded 2-core machine made the N = 1e6 simulation 12 times
slower (77 ms against 6.5 ms single-threaded, measured); products are cut into row chunks
below it instead."""


def matmul(a: Array, b: Array) -> Array:
    """``a @ b`` for 2-D ``a`` (rows x k) and ``b`` (k x cols), in single-threaded row chunks."""
    rows, inner = a.shape
    cols = b.shape[1]
    chunk = max(1, _SINGLE_THREAD_FLOPS // max(1, inner * cols))
    if rows <= chunk:
        return a @ b
    out = np.empty((rows, cols))
    for i in range(0, rows, chunk):
        np.matmul(a[i : i + chunk], b, out=out[i : i + chunk])
    return out


_TOEPLITZ_INDEX: dict[int, tuple[NDArray[np.intp], NDArray[np.bool_]]] = {}


def _toeplitz_index(blk: int) -> tuple[NDArray[np.intp], NDArray[np.bool_]]:
    """``idx[l, r] = r - l`` where ``r >= l``, else ``blk`` (a zero row), for block Toeplitz."""
    if blk not in _TOEPLITZ_INDEX:
        r = np.arange(blk)
        diff = r[None, :] - r[:, None]
        _TOEPLITZ_INDEX[blk] = (np.where(diff >= 0, diff, blk), diff >= 0)
    return _TOEPLITZ_INDEX[blk]


_TW_INDEX: dict[tuple[int, int, int, int], NDArray[np.intp]] = {}


def _tw_index(blk: int, m: int, p: int, n: int) -> NDArray[np.intp]:
    """Where each entry of a level's ``tw`` ((blk m) x (blk p + n)) comes from in
    ``concatenate([h.ravel(), w.ravel()])``, ``h`` (blk+1, p, m) and ``w`` (blk, n, m):
    ``tw[l m + a, r p + q] = h[idx[l, r], q, a]`` and ``tw[l m + a, blk p + i] = w[l, i, a]``.

    One gather through this cached index builds ``tw`` in its final layout, instead of a
    gather, a transposing copy and a concatenation (three passes over the matrix; the same
    values, so the same results); 25 % less time per level build for the slider (measured)."""
    key = (blk, m, p, n)
    if key not in _TW_INDEX:
        idx, _ = _toeplitz_index(blk)
        rows_l = np.arange(blk)[:, None, None, None]
        rows_a = np.arange(m)[None, :, None, None]
        cols_r = np.arange(blk)[None, None, :, None]
        cols_q = np.arange(p)[None, None, None, :]
        t = idx[rows_l, cols_r] * (p * m) + cols_q * m + rows_a  # (blk, m, blk, p)
        l3 = np.arange(blk)[:, None, None]
        a3 = np.arange(m)[None, :, None]
        i3 = np.arange(n)[None, None, :]
        w = (blk + 1) * p * m + l3 * (n * m) + i3 * m + a3  # (blk, m, n)
        _TW_INDEX[key] = np.concatenate([t.reshape(blk * m, blk * p), w.reshape(blk * m, n)], axis=1).astype(np.intp)
    return _TW_INDEX[key]


@dataclass(frozen=True, eq=False)
class _Level:
    """One level of the blocked evaluation, for block length ``blk``.

    ``tw`` ((blk m) x (blk p + n)): one product with the block's inputs gives the
    within-block convolution (first ``blk p`` columns) and the block sum ``f_j`` (last n).
    ``omat`` (n x (blk p)): the block start state's contribution ``C Phi^r s_j``.
    ``e_next``: ``Phi^blk - I``, the next level's ``E``.
    """

    blk: int
    m: int
    p: int
    tw: Array
    omat: Array
    e_next: Array


def _level(e: Array, b: Array | None, c: Array | None, d: Array | None, blk: int) -> _Level:
    """Precompute a level for ``(E, B, C, D)``; ``b = c = None``, ``d = None`` mean ``I, I, 0``."""
    n = e.shape[0]
    pw = powers_minus_identity(e, blk)  # (blk+1, n, n)
    eye = np.eye(n)
    if b is None:
        # next-level system: B = I, C = I, D = 0 (its outputs are its states)
        m = p = n
        phi_r = pw[:blk] + eye  # Phi^r, r = 0 .. blk-1
        h = np.empty((blk + 1, n, n))
        h[0] = 0.0
        h[1:blk] = phi_r[: blk - 1]
        h[blk] = 0.0
        omat = phi_r.transpose(2, 0, 1).reshape(n, blk * n)  # omat[i, r n + q] = Phi^r[q, i]
        w = phi_r[::-1]  # W_l = Phi^(blk-1-l)
    else:
        assert c is not None and d is not None
        m, p = b.shape[1], c.shape[0]
        cb = c @ b
        cp = c @ pw[:blk]  # (blk, p, n): C P_r
        h = np.empty((blk + 1, p, m))
        h[0] = d
        h[1:blk] = cb + cp[: blk - 1] @ b
        h[blk] = 0.0
        omat = (cp + c).transpose(2, 0, 1).reshape(n, blk * p)
        w = (pw[:blk] @ b + b)[::-1]  # (blk, n, m): W_l = Phi^(blk-1-l) B
    # tw[l m + a, r p + q] = H_(r-l)[q, a] for r >= l; tw[l m + a, blk p + i] = W_l[i, a]
    tw = np.concatenate([h.ravel(), w.ravel()])[_tw_index(blk, m, p, n)]
    return _Level(blk=blk, m=m, p=p, tw=tw, omat=omat, e_next=pw[blk])


_RECENT_LEVELS: OrderedDict[tuple[object, ...], _Level] = OrderedDict()
_RECENT_LOCK = threading.Lock()
RECENT_LEVELS = 32
"""How many recently built levels of small systems are kept per process, by their matrices' bytes."""
_SMALL_LEVEL = 8192
"""Largest ``tw`` (entries) a level may have to be kept: the slider model's (32 x 34, 64 x 66), not its
sensitivity system (198 x 192; its levels are hardly ever rebuilt with the same matrices)."""


def _level_cached(e: Array, b: Array | None, c: Array | None, d: Array | None, blk: int) -> _Level:
    """:func:`_level`, or the same level built before for bit-for-bit the same matrices (a pure
    function of them, so the results are the same). An output-error search evaluates the cost at
    a candidate and then the residual and Jacobian there, whose model is often bit-for-bit the
    same (measured on bench400: 35 % of the slider model's level builds repeated one of the last
    few); a system built once per evaluation cannot keep them itself."""
    parts: list[object] = [blk, e.shape, e.tobytes()]
    if b is not None:
        assert c is not None and d is not None
        parts += [b.shape, c.shape, b.tobytes(), c.tobytes(), d.tobytes()]
    key = tuple(parts)
    with _RECENT_LOCK:  # a Dask worker may run tasks in threads
        hit = _RECENT_LEVELS.get(key)
        if hit is not None:
            _RECENT_LEVELS.move_to_end(key)
            return hit
    lev = _level(e, b, c, d, blk)
    if lev.tw.size <= _SMALL_LEVEL:
        for a in (lev.tw, lev.omat, lev.e_next):
            a.flags.writeable = False  # shared between systems from now on
        with _RECENT_LOCK:
            _RECENT_LEVELS[key] = lev
            if len(_RECENT_LEVELS) > RECENT_LEVELS:
                _RECENT_LEVELS.popitem(last=False)
    return lev


@dataclass(frozen=True, eq=False)
class StateSpace:
    """A discrete LTI system ``x+ = x + E x + B u``, ``y = C x + D u`` (module docstring).

    Attributes:
      e: ``E = Phi - I`` (n x n), the dynamics in delta form.
      b: input matrix (n x m).
      c: output matrix (p x n).
      d: feedthrough (p x m).
    """

    e: Array
    b: Array
    c: Array
    d: Array
    _levels: dict[tuple[int, int], _Level] = field(default_factory=dict, init=False, repr=False)

    def __post_init__(self) -> None:
        n = self.e.shape[0] if self.e.ndim == 2 else -1
        m = self.b.shape[1] if self.b.ndim == 2 else -1
        p = self.c.shape[0] if self.c.ndim == 2 else -1
        if (
            n < 1
            or self.e.shape != (n, n)
            or self.b.shape != (n, m)
            or self.c.shape != (p, n)
            or self.d.shape != (p, m)
        ):
            raise ValueError(
                "e, b, c, d must have shapes (n, n), (n, m), (p, n), (p, m), got "
                f"{self.e.shape}, {self.b.shape}, {self.c.shape}, {self.d.shape}"
            )

    @property
    def n_states(self) -> int:
        return int(self.e.shape[0])

    @property
    def n_inputs(self) -> int:
        return int(self.b.shape[1])

    @property
    def n_outputs(self) -> int:
        return int(self.c.shape[0])

    def _level_at(self, k: int, blk: int) -> _Level:
        """Level ``k`` (k-th recursion of block sums) with block length ``blk``, cached."""
        key = (k, blk)
        if key not in self._levels:
            if k == 0:
                self._levels[key] = _level_cached(self.e, self.b, self.c, self.d, blk)
            else:
                below = self._level_at(k - 1, BLOCK)
                self._levels[key] = _level_cached(below.e_next, None, None, None, blk)
        return self._levels[key]

    def _levels_for(self, n_samples: int) -> list[_Level]:
        """Block length ``BLOCK`` at every level but the last, which is one block of the
        remaining length (so no power beyond the trial's length is ever formed)."""
        out = []
        count, k = n_samples, 0
        while count > BLOCK:
            out.append(self._level_at(k, BLOCK))
            count = -(-count // BLOCK)
            k += 1
        out.append(self._level_at(k, count))
        return out

    def simulate(self, u: ArrayLike | None, x0: ArrayLike | None = None, *, n_samples: int | None = None) -> Array:
        """Outputs ``y(0) .. y(N-1)`` ((N x p)) for inputs ``u`` ((N x m)) from ``x(0) = x0`` (n,).

        ``u = None`` is the zero input (then ``n_samples`` gives N): the free response.
        """
        if u is None:
            if n_samples is None:
                raise ValueError("n_samples is required when u is None")
            n = int(n_samples)
            uu = None
        else:
            uu = np.asarray(u, dtype=np.float64)
            if uu.ndim != 2 or uu.shape[1] != self.n_inputs:
                raise ValueError(f"u must have shape (N, {self.n_inputs}), got {uu.shape}")
            n = uu.shape[0]
        x = None
        if x0 is not None:
            x = np.asarray(x0, dtype=np.float64)
            if x.shape != (self.n_states,):
                raise ValueError(f"x0 must have shape ({self.n_states},), got {x.shape}")
            if not np.any(x):
                x = None
        if n == 0:
            return np.zeros((0, self.n_outputs))
        # An unstable system (an identification may try one) overflows to inf / nan: that
        # is its output, which callers check, not a fault to warn about.
        with np.errstate(over="ignore", invalid="ignore"):
            return _run(self._levels_for(n), 0, uu, x, n)

    def transpose(self) -> StateSpace:
        """The transposed system ``(E^T, C^T, B^T, D^T)``.

        Its lifted matrix is the block-transpose of this one's, so ``G^T v = J G_t J v``
        (``J`` reverses time): see :meth:`simulate_adjoint`.
        """
        return StateSpace(e=self.e.T.copy(), b=self.c.T.copy(), c=self.b.T.copy(), d=self.d.T.copy())

    @cached_property
    def _transposed(self) -> StateSpace:
        return self.transpose()

    def simulate_adjoint(self, v: ArrayLike) -> Array:
        """``G^T v`` ((N x m)) for ``v`` ((N x p)), ``G`` this system's lifted matrix (zero x0)."""
        vv = np.asarray(v, dtype=np.float64)
        return self._transposed.simulate(vv[::-1])[::-1]

    def inverse(self) -> StateSpace:
        """The inverse system (``D`` square, invertible): input ``y``, output ``u``.

        From ``y = C x + D u``: ``u = D^-1 (y - C x)`` and
        ``x+ = x + (E - B D^-1 C) x + B D^-1 y``. Its dynamics ``Phi - B D^-1 C`` have the
        system's (transmission) zeros as eigenvalues.
        """
        if self.d.shape[0] != self.d.shape[1]:
            raise ValueError(f"only a square system has an inverse, got D of shape {self.d.shape}")
        dinv = cast(Array, np.linalg.inv(self.d))  # numpy types inv() as floating[Any]
        bd = self.b @ dinv
        return StateSpace(e=self.e - bd @ self.c, b=bd, c=-dinv @ self.c, d=dinv)


def _run(levels: list[_Level], k: int, u: Array | None, x0: Array | None, n: int) -> Array:
    """Outputs (n x p) of level ``k``'s system for inputs ``u`` ((n x m) or None = 0), from x0."""
    lev = levels[k]
    blk, p = lev.blk, lev.p
    nblk = -(-n // blk)
    if u is not None:
        if nblk * blk != n:
            u = np.concatenate([u, np.zeros((nblk * blk - n, lev.m))])
        z = matmul(u.reshape(nblk, blk * lev.m), lev.tw)
        y = z[:, : blk * p]
    else:
        z = None
        y = np.zeros((nblk, blk * p))
    if nblk == 1:
        if x0 is not None:
            y = y + x0 @ lev.omat
    elif z is not None or x0 is not None:
        f = z[:, blk * p :] if z is not None else None
        s = _run(levels, k + 1, f, x0, nblk)  # block start states s_0 .. s_(nblk-1)
        y = y + matmul(s, lev.omat)
    return y.reshape(nblk * blk, p)[:n]
