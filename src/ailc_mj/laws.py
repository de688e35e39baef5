"""Learning laws: how the next trial's input is computed from this trial's input and error.

Every law here has the Arimoto form (eq. 10), possibly followed by a filter::

    U_(k+1) = Q (U_k + L e_k)

with ``L`` the learning operator and ``Q`` an optional robustness filter (identity unless
the law says otherwise). Its input-domain iteration matrix is ``M = Q (I - L G)`` for the
true lifted plant ``G``: ``U_(k+1) - U* = M (U_k - U*)``. The spectral radius of ``M`` decides
asymptotic convergence, its largest singular value monotonic convergence in the 2-norm
(see :mod:`ailc_mj.certificate`).

A law is a small frozen dataclass. ``law.prepare(model)`` does what the law precomputes for
the controller's current nominal model and returns a :class:`LawUpdate`, which computes the
next input and exposes ``L`` (and ``Q``) as O(N) operators for the certificate. Nothing here
forms an N x N matrix.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np

from . import lifted
from .model import Array, DiscreteModel


@runtime_checkable
class LawUpdate(Protocol):
    """A learning law prepared for one nominal model."""

    def __call__(self, u: Array, e: Array) -> Array:
        """``U_(k+1)`` (N,) from ``U_k`` (N,) and ``e_k`` (N,). Inputs are not modified."""
        ...

    def learn(self, v: Array) -> Array:
        """``L v`` (N,)."""
        ...

    def learn_transpose(self, v: Array) -> Array:
        """``L^T v`` (N,)."""
        ...

    def filter(self, v: Array) -> Array:
        """``Q v`` (N,); the identity for unfiltered laws."""
        ...

    def filter_transpose(self, v: Array) -> Array:
        """``Q^T v`` (N,)."""
        ...

    def spectral_radius(self, true: DiscreteModel) -> float | None:
        """Closed-form spectral radius of ``M`` for the true model, or None if none."""
        ...


class LearningLaw(Protocol):
    """A learning law: a name and :meth:`prepare`."""

    @property
    def name(self) -> str: ...

    def prepare(self, model: DiscreteModel) -> LawUpdate: ...


def _check_lam(lam: float) -> None:
    if not (isinstance(lam, (int, float)) and math.isfinite(lam) and 0.0 <= lam < 1.0):
        raise ValueError(f"lam must satisfy 0 <= lam < 1, got {lam}")


@dataclass(frozen=True)
class InverseLaw:
    """The paper's law: ``Gamma = (1 - lam) Ghat^-1`` (eq. 16) in the Arimoto update (eq. 10).

    ``U_(k+1) = U_k + (1 - lam) Ghat^-1 e_k``, with ``Ghat^-1 e`` computed in O(N) by the
    inverse recursion of Appendix A (:func:`ailc_mj.lifted.solve`).

    With an exact model ``I - Gamma G = lam I``: the error shrinks by exactly ``lam`` each
    trial (``lam = 0`` is deadbeat). With a wrong model ``I - Gamma G`` is lower-triangular
    Toeplitz with diagonal ``1 - (1 - lam) h1 / h1hat``, so its spectral radius is that
    number's modulus, while its largest singular value can be far above one: the error may
    grow by orders of magnitude before it converges.

    Attributes:
      lam: designed contraction factor, ``0 <= lam < 1`` (the paper's eigenvalue lambda).
    """

    lam: float = 0.99
    name: str = "inverse"

    def __post_init__(self) -> None:
        _check_lam(self.lam)

    def prepare(self, model: DiscreteModel) -> _InverseUpdate:
        return _InverseUpdate(model=model, gain=1.0 - self.lam)


@dataclass(frozen=True, eq=False)
class _InverseUpdate:
    model: DiscreteModel
    gain: float

    def __call__(self, u: Array, e: Array) -> Array:
        return u + self.learn(e)

    def learn(self, v: Array) -> Array:
        return self.gain * lifted.solve(self.model, v)

    def learn_transpose(self, v: Array) -> Array:
        return self.gain * lifted.solve_transpose(self.model, v)

    def filter(self, v: Array) -> Array:
        return v

    def filter_transpose(self, v: Array) -> Array:
        return v

    def spectral_radius(self, true: DiscreteModel) -> float:
        return abs(1.0 - self.gain * true.first_markov / self.model.first_markov)


def next_input(update: LawUpdate, u: Array, e: Array) -> Array:
    """``update(u, e)`` with the inputs checked: same shape (N,), finite."""
    u = np.asarray(u, dtype=np.float64)
    e = np.asarray(e, dtype=np.float64)
    if u.shape != e.shape or u.ndim != 1:
        raise ValueError(f"U and e must have the same shape (N,), got {u.shape} and {e.shape}")
    return update(u, e)
