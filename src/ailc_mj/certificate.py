"""Convergence certificate of one learning update, for the *true* plant.

For the input-domain iteration matrix ``M = Q (I - L G)`` (:mod:`ailc_mj.laws`):

- ``spectral_radius`` rho(M) < 1: the iteration converges asymptotically (for this fixed
  gain). For the paper's law M is lower-triangular Toeplitz, so rho is closed-form.
- ``sigma_max`` = ||M||_2 < 1: the iteration is a contraction, ``||U_(k+1) - U*||`` shrinks
  every trial (the Banach argument of section 2). The paper conflates the two; with a wrong
  model rho can be < 1 while sigma_max is huge, and the error grows by orders of magnitude
  before it converges. Both are reported.

``G`` is the true plant's lifted model: the experimenter knows it, the controller does not.
sigma_max is the square root of the largest eigenvalue of ``M^T M``, found by Lanczos
(:func:`lanczos_largest`) on O(N) matrix-vector products, so no N x N matrix is formed; below
``dense_limit`` samples it is computed from the dense M instead.

rho: closed-form when the law provides it (the unfiltered inverse and Arimoto laws, whose M
is lower-triangular Toeplitz); otherwise (Q-filtered or norm-optimal laws) the largest
eigenvalue modulus of M, from the dense M up to ``dense_limit`` and from ARPACK's
Arnoldi iteration on matvecs above it (NaN if it does not converge). M is far from normal
for a wrong model, so its eigenvalues are sensitive to rounding; sigma_max is the robust
figure and rho the asymptotic one, as above.

Cost: Lanczos stops at its a-posteriori residual bound or after 60 products; with
clustered top eigenvalues (the norm-optimal law, whose M has many eigenvalues near 1) it
returns the best Ritz value, a lower bound (measured for the norm-optimal law, w = 1e-8,
exact model, N = 1000: 0.99991, where the dense M gives 0.99999996). The Arnoldi
iteration for rho uses tolerance 1e-8 up to N = 500 and 1e-4 above (measured against the
dense eigenvalues at N = 1000: within 3e-3 relative, in 0.05 s, for Q-filtered and
norm-optimal laws whose top eigenvalues cluster; at 1e-6 it did not converge in 200
restarts), and reports NaN when it does not converge rather than an unconverged estimate.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import scipy.linalg

from . import lifted
from .laws import LawUpdate
from .model import Array, DiscreteModel


@dataclass(frozen=True)
class Certificate:
    """rho(M) and ||M||_2 of ``M = Q (I - L G)``; NaN where they could not be computed."""

    spectral_radius: float
    sigma_max: float

    @property
    def monotonic(self) -> bool:
        """True when the update is a 2-norm contraction (sigma_max < 1)."""
        return self.sigma_max < 1.0

    @property
    def asymptotic(self) -> bool:
        """True when the iteration converges asymptotically (rho < 1)."""
        return self.spectral_radius < 1.0


def iteration_matvec(update: LawUpdate, true: DiscreteModel, v: Array) -> Array:
    """``M v = Q (v - L G v)`` (N,)."""
    return update.filter(v - update.learn(lifted.apply(true, v)))


def iteration_rmatvec(update: LawUpdate, true: DiscreteModel, v: Array) -> Array:
    """``M^T v = (I - G^T L^T) Q^T v`` (N,)."""
    w = update.filter_transpose(v)
    return w - lifted.apply_transpose(true, update.learn_transpose(w))


def iteration_matrix(update: LawUpdate, true: DiscreteModel, n: int) -> Array:
    """The dense M (n x n), column by column. For small-n checks and analysis only."""
    eye = np.eye(n)
    return np.stack([iteration_matvec(update, true, eye[:, j]) for j in range(n)], axis=1)


def lanczos_largest(op: Callable[[Array], Array], v0: Array, *, rtol: float = 1e-6, max_steps: int = 60) -> float:
    """Largest eigenvalue of the symmetric positive semi-definite operator ``op`` (Lanczos).

    Plain Lanczos with full reorthogonalization from ``v0``; it stops when the Ritz pair's
    residual bound ``beta_j |s_j|`` is below ``rtol`` times the Ritz value (the standard
    a-posteriori bound, Parlett ch. 13), or after ``max_steps`` operator applications. Each
    step costs one ``op`` and O(j N) for the reorthogonalization. Returns inf when ``op``
    produces non-finite values.
    """
    n = v0.shape[0]
    basis = np.empty((min(max_steps, n), n))
    alpha: list[float] = []
    beta: list[float] = []
    v = v0 / np.linalg.norm(v0)
    theta = 0.0
    for j in range(basis.shape[0]):
        basis[j] = v
        w = op(v)
        if not np.all(np.isfinite(w)):
            return math.inf
        a = float(w @ v)
        w = w - a * v - (beta[-1] * basis[j - 1] if j else 0.0)
        w -= basis[: j + 1].T @ (basis[: j + 1] @ w)  # full reorthogonalization
        b = float(np.linalg.norm(w))
        alpha.append(a)
        vals, vecs = scipy.linalg.eigh_tridiagonal(np.array(alpha), np.array(beta))
        theta = float(vals[-1])
        if b == 0.0 or b * abs(vecs[-1, -1]) <= rtol * abs(theta):
            break
        beta.append(b)
        v = w / b
    return theta


def certify(
    update: LawUpdate,
    true: DiscreteModel,
    n: int,
    *,
    dense_limit: int = 300,
    rtol: float = 1e-6,
) -> Certificate:
    """Certificate of ``update`` on trials of ``n`` samples of the plant ``true``.

    Args:
      update: the prepared learning law.
      true: the true plant's discrete model.
      n: samples per trial.
      dense_limit: at or below this ``n`` use the dense M (exact to rounding).
      rtol: Lanczos tolerance on sigma_max^2 above ``dense_limit``.
    """
    rho = update.spectral_radius(true)
    with np.errstate(all="ignore"):
        if n <= dense_limit:
            m = iteration_matrix(update, true, n)
            if not np.all(np.isfinite(m)):
                return Certificate(float(rho) if rho is not None else math.inf, math.inf)
            sigma = float(np.linalg.norm(m, 2))
            if rho is None:
                rho = float(np.max(np.abs(np.linalg.eigvals(m))))
            return Certificate(float(rho), sigma)
        # A fixed start vector: results are reproducible, and no global random state is used.
        v0 = np.random.default_rng(0).standard_normal(n)
        top = lanczos_largest(
            lambda v: iteration_rmatvec(update, true, iteration_matvec(update, true, v)), v0, rtol=rtol
        )
        sigma = math.sqrt(max(top, 0.0)) if math.isfinite(top) else math.inf
        if rho is None:
            rho = _arnoldi_radius(update, true, n, v0)
    return Certificate(float(rho) if rho is not None else math.nan, sigma)


def _arnoldi_radius(update: LawUpdate, true: DiscreteModel, n: int, v0: Array) -> float:
    """Largest ``|eigenvalue|`` of M by ARPACK on matvecs; NaN when it does not converge."""
    op = scipy.sparse.linalg.LinearOperator(
        (n, n), matvec=lambda v: iteration_matvec(update, true, v), dtype=np.float64
    )
    try:
        small = n <= 500
        vals = scipy.sparse.linalg.eigs(
            op,
            k=1,
            which="LM",
            v0=v0,
            tol=1e-8 if small else 1e-4,
            ncv=min(n - 1, 30) if small else 40,
            maxiter=50 if small else 200,
            return_eigenvectors=False,
        )
        return float(np.max(np.abs(vals)))
    except (scipy.sparse.linalg.ArpackNoConvergence, ValueError, FloatingPointError):
        return math.nan
