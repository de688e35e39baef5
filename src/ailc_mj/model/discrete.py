"""Discrete LTI models on the lifted convention, and their exact parameter sensitivities.

:class:`DiscreteModel` is ``x(i+1) = Phi x(i) + Theta u(i)``, ``y(i) = C x(i)`` (eq. 2), SISO or
MIMO, run as a state-space recursion in delta form on the exact blocked engine of
:mod:`ailc_mj.model.statespace`, and so are its free response, Markov parameters and
sensitivities. Its inverse is a factorized delta form: for SISO the inverse transfer function
(:meth:`DiscreteModel.solve`), for MIMO the left matrix-fraction form of
:mod:`ailc_mj.model.inverse`. :class:`Sensitivity` adds ``dPhi/dP``, ``dTheta/dP`` (and
``dC/dP``) (:mod:`ailc_mj.model.expm` computes them) and runs the output sensitivities
(eqs. 18-19). The sampling convention is the one of :mod:`ailc_mj._types`.

Shapes: a SISO model (``theta`` (n,), ``c`` (n,)) takes and gives 1-D signals, ``U`` (N,),
``Y`` (N,), exactly as the paper's; a MIMO model (``theta`` (n, m), ``c`` (p, n)) takes
``U`` (N, m) and gives ``Y`` (N, p), row ``i`` one sample (any m, p >= 1, also 1).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike

from .._types import Array
from .recursion import all_pole
from .statespace import StateSpace

if TYPE_CHECKING:
    from .inverse import MatrixFractionInverse, StateSpaceInverse


def _faddeev(phi: Array) -> tuple[Array, Array]:
    """Characteristic polynomial and adjugate coefficients of ``phi`` (Faddeev-LeVerrier).

    ``det(zI - phi) = sum_k a_k z^(n-k)`` and ``adj(zI - phi) = sum_k M_k z^(n-1-k)``, from
    ``M_0 = I``, ``a_k = -tr(phi M_(k-1)) / k``, ``M_k = phi M_(k-1) + a_k I``.
    Returns ``a`` (n+1,) and ``mats`` (n x n x n).
    """
    n = phi.shape[0]
    a = np.zeros(n + 1)
    mats = np.zeros((n, n, n))
    a[0] = 1.0
    m_prev = np.eye(n)
    for k in range(1, n + 1):
        mats[k - 1] = m_prev
        pm = phi @ m_prev
        a[k] = -np.trace(pm) / k
        m_prev = pm + a[k] * np.eye(n)
    return a, mats


def _expand_delta(weights: Array, degree: int) -> Array:
    """Coefficients of ``q^-j`` (degree+1,) of ``sum_k weights[k] q^-k (1 - q^-1)^(degree - k)``."""
    out = np.zeros(degree + 1)
    for k, wk in enumerate(weights):
        term = np.array([wk])
        for _ in range(degree - k):
            term = np.convolve(term, [1.0, -1.0])
        out[k : k + term.shape[0]] += term
    return out


def lifted_system(e: Array, b: Array, c: Array) -> StateSpace:
    """The state-space system whose output at sample ``i`` is ``C x(i+1)`` (lifted convention).

    ``C x(i+1) = C (I + E) x(i) + C B u(i)``: the standard form ``y = C' x + D' u`` with
    ``C' = C + C E`` and ``D' = C B``. ``e`` (n x n), ``b`` (n x m), ``c`` (p x n).
    """
    return StateSpace(e=e, b=b, c=c + c @ e, d=c @ b)


@dataclass(frozen=True, eq=False)
class DiscreteModel:
    """Discrete LTI model ``x(i+1) = Phi x(i) + Theta u(i)``, ``y(i) = C x(i)`` (eq. 2).

    Run on the lifted convention of :mod:`ailc_mj._types`: ``U = [u(0) .. u(N-1)]`` gives
    ``Y = [y(1) .. y(N)]``. It runs as a state-space recursion in delta form,
    ``x(i+1) = x(i) + (Phi - I) x(i) + Theta u(i)``, on the exact blocked engine of
    :mod:`ailc_mj.model.statespace` (O(N) flops in BLAS products, no per-sample loop), so its output
    is that of the exact ZOH recursion to rounding on every grid, however fine.

    SISO when ``theta`` and ``c`` are vectors (signals 1-D), MIMO when they are matrices
    (signals ``(N, channels)``): the module docstring.

    Attributes:
      phi: state transition matrix (n x n).
      theta: input vector (n,), or input matrix (n x m).
      c: output row (n,), or output matrix (p x n).
      dt: control period, s.
      phi_minus_identity: ``Phi - I`` (n x n), the dynamics the recursion uses. Give it when
        it is known more precisely than ``phi - I`` computed in double (a discretization
        on a fine grid: :meth:`SpringMassDamper.discretize` does); ``None`` takes
        ``phi - I``.
    """

    phi: Array
    theta: Array
    c: Array
    dt: float
    phi_minus_identity: Array | None = None

    def __post_init__(self) -> None:
        n = self.phi.shape[0] if self.phi.ndim == 2 else -1
        siso = self.theta.ndim == 1 and self.c.ndim == 1
        if siso:
            ok = n >= 1 and self.phi.shape == (n, n) and self.theta.shape == (n,) and self.c.shape == (n,)
        else:
            ok = (
                n >= 1
                and self.phi.shape == (n, n)
                and self.theta.ndim == 2
                and self.c.ndim == 2
                and self.theta.shape[0] == n
                and self.c.shape[1] == n
                and self.theta.shape[1] >= 1
                and self.c.shape[0] >= 1
            )
        if not ok:
            raise ValueError(
                f"phi, theta, c must have shapes (n, n), (n,), (n,) (SISO) or (n, n), (n, m), (p, n) (MIMO), got "
                f"{self.phi.shape}, {self.theta.shape}, {self.c.shape}"
            )
        if self.phi_minus_identity is None:
            object.__setattr__(self, "phi_minus_identity", self.phi - np.eye(n))
        else:
            e = self.phi_minus_identity
            if e.shape != (n, n):
                raise ValueError(f"phi_minus_identity must have shape ({n}, {n}), got {e.shape}")
            # phi must be I + E to rounding (a few ulps of its entries)
            if np.max(np.abs(self.phi - np.eye(n) - e)) > 8.0 * np.finfo(float).eps * max(1.0, np.abs(self.phi).max()):
                raise ValueError("phi_minus_identity must equal phi - I to rounding")

    @classmethod
    def from_delta(cls, e: Array, theta: Array, c: Array, dt: float) -> DiscreteModel:
        """The model with ``Phi - I = e`` (n x n) known exactly; ``phi`` is ``I + e`` rounded."""
        return cls(phi=np.eye(e.shape[0]) + e, theta=theta, c=c, dt=dt, phi_minus_identity=e)

    @property
    def siso(self) -> bool:
        """True for the 1-D convention (``theta`` (n,), ``c`` (n,)): signals are (N,)."""
        return self.theta.ndim == 1

    @property
    def n_inputs(self) -> int:
        """``m``: 1 for a SISO model."""
        return 1 if self.theta.ndim == 1 else int(self.theta.shape[1])

    @property
    def n_outputs(self) -> int:
        """``p``: 1 for a SISO model."""
        return 1 if self.c.ndim == 1 else int(self.c.shape[0])

    @property
    def input_matrix(self) -> Array:
        """``Theta`` as a matrix (n x m), also for a SISO model."""
        return self.theta[:, None] if self.theta.ndim == 1 else self.theta

    @property
    def output_matrix(self) -> Array:
        """``C`` as a matrix (p x n), also for a SISO model."""
        return self.c[None, :] if self.c.ndim == 1 else self.c

    @cached_property
    def system(self) -> StateSpace:
        """The lifted model as a :class:`~ailc_mj.model.StateSpace` (m inputs, p outputs)."""
        assert self.phi_minus_identity is not None
        return lifted_system(self.phi_minus_identity, self.input_matrix, self.output_matrix)

    def _require_siso(self, what: str) -> None:
        if not self.siso:
            raise ValueError(f"{what} is defined for a SISO model only, got {self.n_outputs} x {self.n_inputs}")

    @cached_property
    def inverse_filter(self) -> tuple[Array, Array]:
        """``G^-1 = a(q) / b(q)`` in delta form: ``(corr, b)``, both in powers of ``q^-1`` (SISO).

        With ``E = Phi - I``, ``det(wI - E) = sum_k c_k w^(n-k)`` and
        ``adj(wI - E) = sum_k N_k w^(n-1-k)`` (Faddeev-LeVerrier on E, whose entries are
        small, so no precision is lost) and ``w = z - 1``, the lifted inverse is::

            a(q) = (1 - q^-1)^n + sum_(k>=1) c_k q^-k (1 - q^-1)^(n-k)
            b(q) = sum_k (C N_k Theta) q^-k (1 - q^-1)^(n-1-k)

        The leading ``(1 - q^-1)^n`` is applied as repeated differences (exact for a smooth
        signal, where its expanded coefficients would lose ``eps / |A dt|^n`` of the result);
        the rest of ``a``, ``corr`` (n+1,), is of order ``|A dt|`` and is expanded. ``b`` (n,),
        expanded, is the recursive part: its roots are the model's zeros (here the sampling
        zero near -1, represented to ``eps`` absolute, as any double representation of it is).
        """
        self._require_siso("inverse_filter")
        assert self.phi_minus_identity is not None
        coef, adj = _faddeev(self.phi_minus_identity)
        beta = np.einsum("j,kjl,l->k", self.c, adj, self.theta)
        n = self.order
        corr = _expand_delta(np.concatenate([[0.0], coef[1:]]), n)
        return corr, _expand_delta(beta, n - 1)

    @cached_property
    def _mimo_inverse(self) -> MatrixFractionInverse | StateSpaceInverse:
        from .inverse import MatrixFractionInverse

        return MatrixFractionInverse.of(self)

    def solve(self, z: ArrayLike) -> Array:
        """``G^-1 z`` ((N,) or (N, m)): the input that makes the model (from rest) output ``Y = z``.

        SISO: Appendix A's forward substitution, run as the factorized inverse ``a(q) / b(q)``
        of :attr:`inverse_filter`: differences, then one compiled recursion (``lfilter``,
        reached by :func:`ailc_mj.model.recursion.all_pole`) whose pole is the model's zero.
        Why not the blocked engine on the state-space inverse system
        (:meth:`ailc_mj.model.StateSpace.inverse`): that system's Markov parameters are
        ``~1/h_1`` and alternate (pole near -1), so a block's convolution sums large terms
        that cancel, and it lost 30 to 100 times more than this sequential form (measured
        against mpmath). MIMO (square, ``H_1`` invertible): the same idea in matrix form,
        :class:`ailc_mj.model.inverse.MatrixFractionInverse`.
        """
        zz = np.asarray(z, dtype=np.float64)
        if not self.siso:
            return self._mimo_inverse.solve(zz)
        if self.first_markov == 0.0:
            raise ValueError("the model has C Theta = 0: the lifted G is singular")
        if zz.ndim != 1:
            raise ValueError(f"z must have shape (N,), got {zz.shape}")
        corr, b = self.inverse_filter
        n = zz.shape[0]
        w = np.convolve(zz, corr)[:n]  # the small part of a(q), a 3-tap FIR here
        d = zz
        for _ in range(self.order):  # (1 - q^-1)^n z, zero before the trial
            nxt = np.empty(n)
            nxt[:1] = d[:1]
            np.subtract(d[1:], d[:-1], out=nxt[1:])
            d = nxt
        w += d
        return all_pole(b, w)

    @cached_property
    def _characteristic(self) -> tuple[Array, Array]:
        """Faddeev-LeVerrier of Phi: (characteristic polynomial, adjugate coefficients), once
        for both :attr:`denominator` and :attr:`numerator`."""
        return _faddeev(self.phi)

    @cached_property
    def denominator(self) -> Array:
        """``a``: characteristic polynomial of Phi (n+1,), ``a_0 = 1``: ``G = b(q) / a(q)``.

        Derived from ``phi`` for laws that need the transfer function; the model itself
        does not run through it (its coefficients lose precision as dt shrinks).
        """
        return self._characteristic[0]

    @cached_property
    def numerator(self) -> Array:
        """``b_k = C M_k Theta`` (n,), ``M_k`` the adjugate coefficients: ``b_0 = C Theta = h_1`` (SISO)."""
        self._require_siso("numerator")
        b: Array = np.einsum("j,kjl,l->k", self.c, self._characteristic[1], self.theta)
        return b

    @property
    def order(self) -> int:
        return int(self.phi.shape[0])

    @property
    def first_markov(self) -> Any:
        """``H_1 = C Theta``, the diagonal (block) of the lifted G (eq. 8): a float for a SISO
        model (must be non-zero), a (p x m) matrix for a MIMO one."""
        if self.siso:
            return float(self.c @ self.theta)
        return self.c @ self.theta

    def markov(self, n: int) -> Array:
        """Markov parameters ``H_1 .. H_n``, ``H_j = C Phi^(j-1) Theta``: (n,) SISO, (n, p, m) MIMO.

        ``H_(j+1) = C Phi^j Theta`` is the free response from ``x0 = Theta`` (column by
        column for MIMO): the exact state recursion, not a polynomial filter.
        """
        if self.siso:
            if n <= 0:
                return np.zeros(0)
            return np.concatenate([[self.first_markov], self.free_response(self.theta, n - 1)])
        p, m = self.n_outputs, self.n_inputs
        out = np.zeros((max(n, 0), p, m))
        if n <= 0:
            return out
        out[0] = self.first_markov
        for k in range(m):
            out[1:, :, k] = self.free_response(self.theta[:, k], n - 1)
        return out

    def free_response(self, x0: ArrayLike, n: int) -> Array:
        """``d x0 = [C Phi x0 .. C Phi^n x0]`` ((n,) SISO, (n, p) MIMO): an unforced trial's output."""
        y = self.system.simulate(None, np.asarray(x0, dtype=np.float64), n_samples=n)
        return y[:, 0] if self.siso else y

    def simulate(self, u: ArrayLike, x0: ArrayLike | None = None) -> Array:
        """``Y = G U + d x0`` (eq. 6) for one trial, O(N): ``U`` (N,) -> ``Y`` (N,) SISO,
        ``U`` (N, m) -> ``Y`` (N, p) MIMO."""
        u = np.asarray(u, dtype=np.float64)
        x = None if x0 is None else np.asarray(x0, dtype=np.float64)
        if self.siso:
            if u.ndim != 1:
                raise ValueError(f"U must have shape (N,), got {u.shape}")
            return self.system.simulate(u[:, None], x)[:, 0]
        if u.ndim != 2 or u.shape[1] != self.n_inputs:
            raise ValueError(f"U must have shape (N, {self.n_inputs}), got {u.shape}")
        return self.system.simulate(u, x)

    def transposed(self) -> DiscreteModel:
        """The model whose lifted G is ``J G^T J`` (J reverses time): ``(Phi^T, C^T, Theta^T)``.

        Its Markov blocks are ``H_j^T``, so ``G^T V = J G_t J V`` and ``G^-T Z = J G_t^-1 J Z``
        (:mod:`ailc_mj.model.lifted`). A SISO model is its own transpose in this sense.
        """
        if self.siso:
            return self
        assert self.phi_minus_identity is not None
        return DiscreteModel.from_delta(self.phi_minus_identity.T.copy(), self.c.T.copy(), self.theta.T.copy(), self.dt)
