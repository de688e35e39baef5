"""``dU = (G^T G + w I)^-1 G^T e`` for any lifted model (SISO of any order, or MIMO), in O(N).

The minimizer of ``sum_(k=1..N) |e(k) - C x(k)|^2 + w sum_(i=0..N-1) |dU(i)|^2`` over
``x(i+1) = Phi x(i) + Theta dU(i)``, ``x(0) = 0`` (the lifted convention of
:mod:`ailc_mj._types`: ``e`` row ``i`` is the error at sample ``i + 1``) is that ``dU``. The
finite-horizon LQ tracking solution computes it exactly:

- backward Riccati (depends on the model, ``w`` and N only; cached per N):
  ``P_N = C^T C``, ``R_i = w I + Theta^T P_(i+1) Theta``, ``K_i = R_i^-1 Theta^T P_(i+1) Phi``,
  ``F_i = R_i^-1 Theta^T``, ``Acl_i = Phi - Theta K_i``,
  ``P_i = C^T C + Phi^T P_(i+1) Acl_i``; O(n^3) per step;
- backward costate ``s_(i+1)`` (row ``S[i]``): ``S[N-1] = C^T e(N-1)``,
  ``S[i] = C^T e(i) + Acl_(i+1)^T S[i+1]``;
- forward ``dU(i) = F_i S[i] - K_i x(i)``, ``x(i+1) = Phi x(i) + Theta dU(i)``.

Run from the end, the Riccati recursion reaches its stationary solution after a number of
steps that depends on the model and ``w`` but not on N; from there on (towards sample 0)
every gain equals the stationary one, so the recursion stops and fills them in (stationary:
``P`` changed by at most 4 eps of its size in one step; checked on batches of steps, which
finds the same first step as a check per step). Per step it is two products for
``[P Theta, P Phi]`` and ``Theta^T`` of that, and ``P_i = C^T C + Phi^T (P Phi - P Theta K_i)``;
``F_i`` and ``Acl_i`` are formed for all steps at once afterwards. The two passes over the
stationary steps are then LTI systems, run on the exact blocked engine of
:mod:`ailc_mj.model.statespace` in delta form (``Acl - I = E - Theta K``).

The time-varying tail near the trial's end (``T`` steps, ``T`` independent of N) is linear
in its inputs too, so it is precomputed with the gains, per chunk of ``B`` steps
(:class:`Chunk`), as the dense maps of the two recursions over that chunk: backward
``[f(a..b-1); S[a] - S[b]] = Hb [e(a..b-1); S[b]]`` and forward
``[dU(a..b-1); x(b) - x(a)] = Hf [x(a); f(a..b-1)]`` (``f(i) = F_i S[i]``). They are built
from one-step maps by merging neighbouring blocks pairwise, all pairs of a level at once
(log2 B batched products; :func:`_merge_backward`, :func:`_merge_forward`), with the
transitions kept in delta form (``Phi(a, b) - I``, composed as ``X + Y + X Y``), and make
each solve a few matrix-vector products per chunk instead of a per-sample loop of small
products. ``B`` (a power of two, ``<= CHUNK``) keeps the maps small: ``T B`` entries at
most about :data:`CHUNK_ENTRIES` per pass, no N x N matrix; a tail too long for that runs
as the per-sample loop. Cost: O(N n^2) per solve plus O(T B) for the tail.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import cast

import numpy as np

from .._types import Array
from ..model import DiscreteModel
from ..model.statespace import StateSpace

_EPS = float(np.finfo(np.float64).eps)

CHUNK = 64
"""Steps per chunk of the tail's dense maps at most."""

CHUNK_ENTRIES = 1 << 20
"""About the most entries of all chunks' maps of one pass together (8 MiB): a long tail gets
shorter chunks; one that would need chunks of fewer than :data:`MIN_CHUNK` steps runs as the
per-sample loop instead."""

MIN_CHUNK = 8
"""Steps per chunk at least (shorter chunks gain little over the loop)."""


@dataclass(frozen=True, eq=False)
class Chunk:
    """One chunk ``a .. b-1`` of the tail: ``out = h @ concat(inputs)`` (module docstring).

    Backward: ``h`` ((B m + n) x (B p + n)) maps ``[e(a..b-1) flattened; S[b]]`` to
    ``[f(a..b-1) flattened; S[a] - S[b]]``. Forward: ``h`` ((B m + n) x (n + B m)) maps
    ``[x(a); f(a..b-1) flattened]`` to ``[dU(a..b-1) flattened; x(b) - x(a)]`` (the state
    differences: delta form).
    """

    a: int
    b: int
    h: Array


@dataclass(frozen=True, eq=False)
class Gains:
    """The Riccati gains for one N: per step ``K_i`` (N, m, n), ``F_i`` (N, m, n), ``Acl_i - I``
    (N, n, n); steps ``0 .. stationary`` all equal step 0's; the stationary passes as systems;
    the tail's dense maps per chunk, backward (rows ``lo .. N-1``, last chunk first) and
    forward (rows ``start .. N-1``, first chunk first)."""

    k: Array
    f: Array
    acl_minus_identity: Array
    stationary: int
    backward: StateSpace | None
    forward: StateSpace | None
    backward_tail: tuple[Chunk, ...] = ()
    forward_tail: tuple[Chunk, ...] = ()


@dataclass(frozen=True, eq=False)
class LQTracking:
    """``(G^T G + w I)^-1 G^T`` of ``model`` with weight ratio ``w`` > 0 (module docstring).

    Signals: ``e`` (N, p) -> ``dU`` (N, m) (a SISO model's (N,) signals are taken as one column).
    ``dense_tail``: False runs the tail as the plain per-sample recursion (the reference the
    chunked maps are tested against).
    """

    model: DiscreteModel
    w: float
    dense_tail: bool = True
    _cache: dict[int, Gains] = field(default_factory=dict, repr=False)

    def gains(self, n_steps: int) -> Gains:
        """The backward Riccati recursion for ``n_steps`` steps, stopped at stationarity (cached).

        Only the time-varying tail is stored (steps ``stationary .. N-1``); earlier steps have
        the gains of step ``stationary``, so memory does not grow with N.
        """
        if n_steps in self._cache:
            return self._cache[n_steps]
        mdl = self.model
        e, th, c = mdl.phi_minus_identity, mdl.input_matrix, mdl.output_matrix
        assert e is not None
        n, m = th.shape
        phi = mdl.phi
        th_t, phi_t = np.ascontiguousarray(th.T), np.ascontiguousarray(phi.T)
        th_phi = np.concatenate((th, phi), axis=1)
        ctc = c.T @ c
        p = ctc.copy()
        w_eye = self.w * np.eye(m)
        ks: list[Array] = []
        rs: list[Array] = []
        window = [p]  # P_(i+1) .. of the steps not yet checked for stationarity
        stationary = 0
        for i in range(n_steps - 1, -1, -1):
            y = p @ th_phi  # [P Theta, P Phi]
            z = th_t @ y  # [Theta^T P Theta, Theta^T P Phi]
            r = z[:, :m] + w_eye
            k = z[:, m:] / r if m == 1 else cast(Array, np.linalg.solve(r, z[:, m:]))  # numpy types solve() as floating
            ks.append(k)
            rs.append(r)
            p_new = phi_t @ (y[:, m:] - y[:, :m] @ k) + ctc  # C^T C + Phi^T P (Phi - Theta K)
            p = 0.5 * (p_new + p_new.T)
            window.append(p)
            if len(window) > _CHECK or i == 0:
                hit = _first_stationary(window, first=len(ks) - len(window) + 1)
                if hit is not None:  # P stopped changing at step n_steps - 1 - hit
                    del ks[hit + 1 :], rs[hit + 1 :]
                    stationary = n_steps - 1 - hit
                    break
                window = window[-1:]
        k_all = np.array(ks[::-1])
        r_all = np.array(rs[::-1])
        if m == 1:
            f_all = th_t[None] / r_all
        else:
            f_all = cast(Array, np.linalg.solve(r_all, np.broadcast_to(th_t, (r_all.shape[0], m, n))))  # as above
        a_all = e[None] - th[None] @ k_all
        backward = forward = None
        if stationary >= 2:
            ai, ki, fi = a_all[0], k_all[0], f_all[0]
            ct = c.T
            # backward, reversed time: z(r+1) = Acl^T z(r) + C^T e, output F z(r+1)
            backward = StateSpace(e=ai.T.copy(), b=ct.copy(), c=fi + fi @ ai.T, d=fi @ ct)
            # forward: x(i+1) = Acl x(i) + Theta f(i); outputs dU(i) = f(i) - K x(i) and x(i)
            forward = StateSpace(
                e=ai.copy(), b=th.copy(), c=np.vstack([-ki, np.eye(n)]), d=np.vstack([np.eye(m), np.zeros((n, m))])
            )
        out = Gains(
            k=k_all, f=f_all, acl_minus_identity=a_all, stationary=stationary, backward=backward, forward=forward
        )
        if self.dense_tail:
            out = _with_tail(out, mdl, n_steps)
        self._cache[n_steps] = out
        return out

    def solve(self, err: Array) -> Array:
        """``(G^T G + w I)^-1 G^T err``: (N, p) -> (N, m) (or (N,) -> (N,) for a SISO model)."""
        err = np.asarray(err, dtype=np.float64)
        siso = err.ndim == 1
        ee = err[:, None] if siso else err
        nn = ee.shape[0]
        if nn == 0:
            return np.zeros_like(err)
        gn = self.gains(nn)
        mdl = self.model
        e, th, c = mdl.phi_minus_identity, mdl.input_matrix, mdl.output_matrix
        assert e is not None
        n, m = th.shape
        st = gn.stationary
        lo, start = _tail_rows(gn)
        f = np.empty((nn, m))
        du = np.empty((nn, m))
        if gn.backward_tail:
            s_lo = np.zeros(n)  # S[N] = 0
            for ch in gn.backward_tail:
                z = ch.h @ np.concatenate((ee[ch.a : ch.b].ravel(), s_lo))
                f[ch.a : ch.b] = z[:-n].reshape(ch.b - ch.a, m)
                s_lo = s_lo + z[-n:]
        else:
            s_lo = _costate_loop(gn, c.T, ee, lo, f)
        x = np.zeros(n)
        if gn.backward is not None and gn.forward is not None:
            f[: st - 1] = gn.backward.simulate(ee[st - 2 :: -1], s_lo)[::-1]
            out = gn.forward.simulate(f[:st])
            du[:st] = out[:, :m]
            x_last = out[-1, m:]
            x = x_last + gn.acl_minus_identity[0] @ x_last + th @ f[st - 1]  # x(st)
        if gn.forward_tail:
            for ch in gn.forward_tail:
                z = ch.h @ np.concatenate((x, f[ch.a : ch.b].ravel()))
                du[ch.a : ch.b] = z[:-n].reshape(ch.b - ch.a, m)
                x = x + z[-n:]
        else:
            for i in range(start, nn):
                du[i] = f[i] - _at(gn.k, st, i) @ x
                x = x + (e @ x + th @ du[i])
        return du[:, 0] if siso else du


_Block = tuple[Array, Array, Array, Array]
"""The maps of one block of tail steps, batched over the first axis (:func:`_merge_backward`)."""

_CHECK = 16
"""Riccati steps between two (batched) stationarity checks."""


def _first_stationary(window: list[Array], first: int) -> int | None:
    """The first step index (counted from the end, ``first`` for ``window[1]``) whose ``P``
    differs from the one before by at most 4 eps of its size, or None: "stopped changing" to
    rounding, not bit for bit (the last ulp can flutter forever). Step 0 (``P_(N-1)`` against
    ``P_N = C^T C``) is never stationary."""
    ps = np.array(window)
    moved = np.abs(ps[1:] - ps[:-1]).max(axis=(1, 2)) > 4.0 * _EPS * np.abs(ps[:-1]).max(axis=(1, 2))
    for j in np.flatnonzero(~moved):
        if first + j > 0:
            return int(first + j)
    return None


def _at(arr: Array, st: int, i: int) -> Array:
    """The gain of step ``i`` (tail index ``i - st``, or the stationary one)."""
    gain: Array = arr[max(i - st, 0)]
    return gain


def _tail_rows(gn: Gains) -> tuple[int, int]:
    """The first costate row (``lo``) and the first forward row (``start``) of the tail."""
    if gn.backward is None:
        return 0, 0
    return gn.stationary - 1, gn.stationary


def _costate_loop(gn: Gains, ct: Array, ee: Array, lo: int, f: Array) -> Array:
    """The backward tail as the plain recursion: fills ``f[lo:]``, returns ``S[lo]``."""
    nn, st = ee.shape[0], gn.stationary
    s = np.empty((nn - lo, ct.shape[0]))
    s[-1] = ct @ ee[nn - 1]
    for i in range(nn - 2, lo - 1, -1):
        si1 = s[i + 1 - lo]
        s[i - lo] = ct @ ee[i] + si1 + _at(gn.acl_minus_identity, st, i + 1).T @ si1
    idx = np.maximum(np.arange(lo, nn) - st, 0)
    f[lo:] = np.einsum("imn,in->im", gn.f[idx], s)
    out: Array = s[0]
    return out


def _chunk_length(rows: int, width: int) -> int:
    """Steps per chunk (a power of two) for a tail of ``rows`` steps of ``width`` channels
    (module docstring), 0 if the chunks would be shorter than :data:`MIN_CHUNK` (the loop
    runs instead)."""
    steps = 1
    while steps < min(rows, CHUNK):
        steps *= 2
    while steps > MIN_CHUNK and rows * steps * width * width > CHUNK_ENTRIES:
        steps //= 2
    return steps if rows * steps * width * width <= CHUNK_ENTRIES else 0


def _merge_backward(lo: _Block, hi: _Block) -> _Block:
    """The backward maps of blocks ``[a, c)`` (``lo``) and ``[c, b)`` (``hi``) as one block
    ``[a, b)``, batched over the first axis. A block is ``(Fe, FS, Se, Sd)``:
    ``f(a..b-1) = Fe e(a..b-1) + FS S[b]``, ``S[a] = Se e(a..b-1) + S[b] + Sd S[b]``
    (``Sd = Phi(a, b) - I``, delta form as in :mod:`ailc_mj.model.statespace`)."""
    fe1, fs1, se1, sd1 = lo
    fe2, fs2, se2, sd2 = hi
    k, rm, cp = fe1.shape
    fe = np.zeros((k, 2 * rm, 2 * cp))
    fe[:, :rm, :cp] = fe1
    fe[:, :rm, cp:] = fs1 @ se2  # S[c] = Se2 e2 + (I + Sd2) S[b]
    fe[:, rm:, cp:] = fe2
    fs = np.concatenate((fs1 + fs1 @ sd2, fs2), axis=1)
    se = np.concatenate((se1, se2 + sd1 @ se2), axis=2)
    return fe, fs, se, sd1 + sd2 + sd1 @ sd2


def _merge_forward(lo: _Block, hi: _Block) -> _Block:
    """The forward maps of blocks ``[a, c)`` (``lo``) and ``[c, b)`` (``hi``) as one block, batched.
    A block is ``(Dx, Df, Xd, Xf)``: ``dU(a..b-1) = Dx x(a) + Df f(a..b-1)``,
    ``x(b) = x(a) + Xd x(a) + Xf f(a..b-1)`` (``Xd = Phi(b, a) - I``)."""
    dx1, df1, xd1, xf1 = lo
    dx2, df2, xd2, xf2 = hi
    k, rm, _ = df1.shape
    df = np.zeros((k, 2 * rm, 2 * rm))
    df[:, :rm, :rm] = df1
    df[:, rm:, :rm] = dx2 @ xf1  # x(c) = (I + Xd1) x(a) + Xf1 f1
    df[:, rm:, rm:] = df2
    dx = np.concatenate((dx1, dx2 + dx2 @ xd1), axis=1)
    xf = np.concatenate((xf1 + xd2 @ xf1, xf2), axis=2)
    return dx, df, xd1 + xd2 + xd2 @ xd1, xf


def _tree(leaves: _Block, merge: Callable[[_Block, _Block], _Block], steps: int) -> _Block:
    """Merge ``leaves`` (one step each, batched, a multiple of ``steps``) pairwise, level by
    level, into blocks of ``steps`` steps: log2(steps) batched products instead of a loop."""
    blocks = leaves
    width = 1
    while width < steps:
        even = (blocks[0][0::2], blocks[1][0::2], blocks[2][0::2], blocks[3][0::2])
        odd = (blocks[0][1::2], blocks[1][1::2], blocks[2][1::2], blocks[3][1::2])
        blocks = merge(even, odd)
        width *= 2
    return blocks


def _with_tail(gn: Gains, mdl: DiscreteModel, nn: int) -> Gains:
    """``gn`` with the dense maps of its time-varying tail (module docstring)."""
    ct, th = mdl.output_matrix.T, mdl.input_matrix
    n, m = th.shape
    p = ct.shape[1]
    st = gn.stationary
    lo, start = _tail_rows(gn)
    width = max(m, p)
    bl, fl = _chunk_length(nn - lo, width), _chunk_length(nn - start, width)
    if bl == 0 or fl == 0:
        return gn

    def gather(arr: Array, first: int, last: int) -> Array:  # the gains of steps first .. last-1 (first >= st - 1)
        if first >= st:
            return arr[first - st : last - st]
        return np.concatenate((arr[:1], arr[: last - st]))

    # backward leaves, steps lo .. N-1: f(i) = F_i C^T e(i) + F_i (I + Acl_(i+1)^T - I) S[i+1]
    rows = nn - lo
    pad = -rows % bl  # dummy steps before lo (all maps zero: S passes through)
    a_next = np.zeros((rows + pad, n, n))
    a_next[pad:-1] = np.swapaxes(gather(gn.acl_minus_identity, lo + 1, nn), 1, 2)  # Acl_N: S[N] = 0
    f_i = np.zeros((rows + pad, m, n))
    f_i[pad:] = gather(gn.f, lo, nn)
    se = np.zeros((rows + pad, n, p))
    se[pad:] = ct
    fe, fs, se, sd = _tree((f_i @ ct, f_i + f_i @ a_next, se, a_next), _merge_backward, bl)
    back = []
    for q in range(fe.shape[0] - 1, -1, -1):  # the last chunk first
        b = nn - (fe.shape[0] - 1 - q) * bl
        a = max(b - bl, lo)
        cut = bl - (b - a)  # the dummy steps of the first chunk
        h = np.block([[fe[q][cut * m :, cut * p :], fs[q][cut * m :]], [se[q][:, cut * p :], sd[q]]])
        back.append(Chunk(a, b, h))
    # forward leaves, steps start .. N-1: dU(i) = f(i) - K_i x(i), x(i+1) = x(i) + (Acl_i - I) x(i) + Theta f(i)
    rows = nn - start
    pad = -rows % fl  # dummy steps after N-1
    dx = np.zeros((rows + pad, m, n))
    dx[:rows] = -gather(gn.k, start, nn)
    df = np.zeros((rows + pad, m, m))
    df[:rows] = np.eye(m)
    xd = np.zeros((rows + pad, n, n))
    xd[:rows] = gather(gn.acl_minus_identity, start, nn)
    xf = np.zeros((rows + pad, n, m))
    xf[:rows] = th
    dx, df, xd, xf = _tree((dx, df, xd, xf), _merge_forward, fl)
    fwd = []
    for q in range(dx.shape[0]):
        a = start + q * fl
        b = min(a + fl, nn)
        keep = (b - a) * m
        h = np.block([[dx[q][:keep], df[q][:keep, :keep]], [xd[q], xf[q][:, :keep]]])
        fwd.append(Chunk(a, b, h))
    return Gains(
        k=gn.k,
        f=gn.f,
        acl_minus_identity=gn.acl_minus_identity,
        stationary=st,
        backward=gn.backward,
        forward=gn.forward,
        backward_tail=tuple(back),
        forward_tail=tuple(fwd),
    )


__all__ = ["CHUNK", "CHUNK_ENTRIES", "MIN_CHUNK", "Chunk", "Gains", "LQTracking"]
