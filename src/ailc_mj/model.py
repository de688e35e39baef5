"""The nominal model: a spring-mass-damper, its discretization and its sensitivities.

Continuous model, eqs. (21)-(22) of the paper, with the mass known::

    x'' + 2 zeta omega_n x' + omega_n^2 x = u / m,   state (x, v),   y = x

The parameter vector is ``P = (zeta, omega_n)`` (dimensionless, rad/s). In MuJoCo terms the
slide joint has stiffness ``k = m omega_n^2`` (N/m) and damping ``c = 2 m zeta omega_n``
(N s/m); :func:`params_from_physical` and :func:`physical_from_params` convert.

Discretization at the control period ``dt`` (eqs. 3-4), both from one block matrix: with
``M = [[A, B], [0, 0]]`` the map ``f(M dt) = [[Phi, Theta], [0, 1]]``, where ``f`` is

- ``"zoh"`` (default): the matrix exponential, the exact zero-order-hold model;
- ``"taylor"``: the exponential's Taylor series truncated after the ``order``-th power,
  ``Phi = sum_{j=0..l} (A dt)^j / j!``, ``Theta = sum_{j=1..l} dt^j A^(j-1) B / j!``
  (the paper's printed closed forms for l = 2 contain slips; this is the series itself).

Exact sensitivities ``dPhi/dP`` and ``dTheta/dP`` come from the same ``f``: for any matrix
power series, ``f([[X, E], [0, X]])`` carries ``f(X)`` on its diagonal blocks and the
directional derivative of ``f`` at ``X`` along ``E`` in its upper-right block (Van Loan's
identity), so both discretizations are differentiated exactly, not by finite differences.

The discrete model is run as a filter, O(N) in compiled code, through its transfer function
(Faddeev-LeVerrier; see :class:`DiscreteModel`). The sampling convention is the one in
:mod:`ailc_mj.lifted`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Literal

import numpy as np
import scipy.signal
from numpy.typing import ArrayLike, NDArray

Array = NDArray[np.float64]
Discretization = Literal["zoh", "taylor"]

PARAM_NAMES: tuple[str, str] = ("zeta", "omega_n")
DISCRETIZATIONS: tuple[str, ...] = ("zoh", "taylor")


def params_from_physical(mass: float, stiffness: float, damping: float) -> tuple[float, float]:
    """(zeta, omega_n) from mass (kg), stiffness (N/m) and damping (N s/m)."""
    omega_n = math.sqrt(stiffness / mass)
    return damping / (2.0 * mass * omega_n), omega_n


def physical_from_params(mass: float, zeta: float, omega_n: float) -> tuple[float, float]:
    """(stiffness N/m, damping N s/m) from mass (kg), zeta and omega_n (rad/s)."""
    return mass * omega_n**2, 2.0 * mass * zeta * omega_n


def _as_params(params: ArrayLike) -> Array:
    p = np.asarray(params, dtype=np.float64)
    if p.shape != (2,):
        raise ValueError(f"params must be (zeta, omega_n) with shape (2,), got {p.shape}")
    if not np.all(np.isfinite(p)) or np.any(p <= 0.0):
        raise ValueError(f"params (zeta, omega_n) must be finite and positive, got {p.tolist()}")
    return p


def _expm_small(x: Array) -> Array:
    """Matrix exponential of a small matrix by scaling and squaring a Taylor series.

    ``exp(x) = exp(x / 2^s)^(2^s)`` with ``|x / 2^s|_1 <= 1/8``, where the degree-12 Taylor
    polynomial is accurate to ``(1/8)^13 / 13! < 1e-20`` relative. For the 3 x 3 and 6 x 6
    matrices here this is as accurate as ``scipy.linalg.expm`` (tested against it) and, unlike
    it, does not go through LAPACK: on a loaded machine threaded BLAS made scipy's 3 x 3
    expm take ~0.4 ms instead of 15 us, which dominated the identification.
    """
    norm = float(np.max(np.sum(np.abs(x), axis=0)))
    s = max(0, math.ceil(math.log2(norm * 8.0))) if norm > 0.125 else 0
    y = x / (2.0**s)
    out = np.eye(x.shape[0])
    term = np.eye(x.shape[0])
    for j in range(1, 13):
        term = term @ y / j
        out = out + term
    for _ in range(s):
        out = out @ out
    return out


def _series(x: Array, method: Discretization, order: int) -> Array:
    """f(x) for the chosen discretization: expm, or the Taylor polynomial of degree ``order``."""
    if method == "zoh":
        return _expm_small(x)
    out = np.eye(x.shape[0])
    term = np.eye(x.shape[0])
    for j in range(1, order + 1):
        term = term @ x / j
        out = out + term
    return out


def _faddeev(phi: Array, dphi: Array) -> tuple[Array, Array, Array, Array]:
    """Characteristic polynomial and adjugate coefficients of ``phi``, with derivatives.

    ``det(zI - phi) = sum_k a_k z^(n-k)`` and ``adj(zI - phi) = sum_k M_k z^(n-1-k)``, from
    the Faddeev-LeVerrier recursion ``M_0 = I``, ``a_k = -tr(phi M_(k-1)) / k``,
    ``M_k = phi M_(k-1) + a_k I``, differentiated term by term along each ``dphi[p]``.

    Returns ``a`` (n+1,), ``mats`` (n x n x n), ``da`` (np x n+1), ``dmats`` (np x n x n x n).
    """
    n = phi.shape[0]
    npar = dphi.shape[0]
    a = np.zeros(n + 1)
    da = np.zeros((npar, n + 1))
    mats = np.zeros((n, n, n))
    dmats = np.zeros((npar, n, n, n))
    a[0] = 1.0
    m_prev = np.eye(n)
    dm_prev = np.zeros((npar, n, n))
    for k in range(1, n + 1):
        mats[k - 1] = m_prev
        dmats[:, k - 1] = dm_prev
        pm = phi @ m_prev
        dpm = dphi @ m_prev + phi @ dm_prev
        a[k] = -np.trace(pm) / k
        da[:, k] = -np.trace(dpm, axis1=1, axis2=2) / k
        m_prev = pm + a[k] * np.eye(n)
        dm_prev = dpm + da[:, k, None, None] * np.eye(n)
    return a, mats, da, dmats


def _fir(coeffs: Array, x: Array) -> Array:
    """Causal FIR ``sum_j coeffs[j] x[n-j]``, truncated to len(x)."""
    return np.convolve(x, coeffs)[: x.shape[0]]


@dataclass(frozen=True, eq=False)
class DiscreteModel:
    """Discrete LTI SISO model ``x(i+1) = Phi x(i) + Theta u(i)``, ``y(i) = C x(i)`` (eq. 2).

    Run on the lifted convention of :mod:`ailc_mj.lifted`: ``U = [u(0) .. u(N-1)]`` gives
    ``Y = [y(1) .. y(N)]``. Internally this is the filter ``a(q) Y = b(q) U + f(q) delta``
    (``q`` the one-sample delay, ``delta`` the unit impulse), with ``a`` the characteristic
    polynomial of Phi, ``b_k = C M_k Theta`` (so ``b_0 = C Theta = h_1``) and
    ``f_k = C Phi M_k x0`` for the free response; ``M_k`` are the adjugate coefficients.

    Attributes:
      phi: state transition matrix (n x n).
      theta: input vector (n,).
      c: output row (n,).
      dt: control period, s.
    """

    phi: Array
    theta: Array
    c: Array
    dt: float
    denominator: Array = field(init=False, repr=False)
    numerator: Array = field(init=False, repr=False)
    _adjugate: Array = field(init=False, repr=False)

    def __post_init__(self) -> None:
        n = self.phi.shape[0]
        if self.phi.shape != (n, n) or self.theta.shape != (n,) or self.c.shape != (n,):
            raise ValueError(
                f"phi, theta, c must have shapes (n, n), (n,), (n,), got "
                f"{self.phi.shape}, {self.theta.shape}, {self.c.shape}"
            )
        a, mats, _, _ = _faddeev(self.phi, np.zeros((0, n, n)))
        object.__setattr__(self, "denominator", a)
        object.__setattr__(self, "numerator", np.einsum("j,kjl,l->k", self.c, mats, self.theta))
        object.__setattr__(self, "_adjugate", mats)

    @property
    def order(self) -> int:
        return self.phi.shape[0]

    @property
    def first_markov(self) -> float:
        """``h_1 = C Theta``, the diagonal of the lifted G (eq. 8); must be non-zero."""
        return float(self.c @ self.theta)

    def markov(self, n: int) -> Array:
        """Markov parameters ``h_1 .. h_n`` with ``h_j = C Phi^(j-1) Theta`` (n,)."""
        impulse = np.zeros(n)
        impulse[0] = 1.0
        return scipy.signal.lfilter(self.numerator, self.denominator, impulse)

    def free_numerator(self, x0: ArrayLike) -> Array:
        """``f_k = C Phi M_k x0``: numerator of the free response to the initial state."""
        x = np.asarray(x0, dtype=np.float64)
        return np.einsum("j,jm,kml,l->k", self.c, self.phi, self._adjugate, x)

    def free_response(self, x0: ArrayLike, n: int) -> Array:
        """``d x0 = [C Phi x0 .. C Phi^n x0]`` (n,): the output of an unforced trial."""
        impulse = np.zeros(n)
        impulse[0] = 1.0
        return scipy.signal.lfilter(self.free_numerator(x0), self.denominator, impulse)

    def simulate(self, u: ArrayLike, x0: ArrayLike | None = None) -> Array:
        """``Y = G U + d x0`` (eq. 6) for one trial: ``U`` (N,) in, ``Y`` (N,) out, O(N)."""
        u = np.asarray(u, dtype=np.float64)
        rhs = _fir(self.numerator, u)
        if x0 is not None and np.any(np.asarray(x0) != 0.0):
            rhs[: self.order] += self.free_numerator(x0)
        return scipy.signal.lfilter([1.0], self.denominator, rhs)


@dataclass(frozen=True, eq=False)
class Sensitivity:
    """Exact parameter derivatives of a :class:`DiscreteModel`.

    Attributes:
      dphi: ``dPhi/dP`` (np x n x n).
      dtheta: ``dTheta/dP`` (np x n).
    """

    model: DiscreteModel
    dphi: Array
    dtheta: Array

    def output(self, u: Array, y: Array, x0: Array | None = None) -> Array:
        """Output sensitivities ``gamma = dY/dP`` (np x N), given ``Y = simulate(u, x0)``.

        The paper's recursion ``xi(i+1) = Phi xi(i) + dPhi x(i) + dTheta u(i)``,
        ``gamma = C xi`` (eqs. 18-19) is itself an LTI system driven by u; run here as the
        derivative of the filter equation ``a Y = b U + f delta``:
        ``a dY = db U + df delta - da Y``, so no per-sample Python loop is needed.
        """
        m = self.model
        a, mats, da, dmats = _faddeev(m.phi, self.dphi)
        db = np.einsum("j,pkjl,l->pk", m.c, dmats, m.theta) + np.einsum("j,kjl,pl->pk", m.c, mats, self.dtheta)
        out = np.empty((self.dphi.shape[0], u.shape[0]))
        for p in range(self.dphi.shape[0]):
            rhs = _fir(db[p], u) - _fir(da[p], y)
            if x0 is not None and np.any(x0 != 0.0):
                # f_k = C Phi M_k x0  ->  df_k = C (dPhi M_k + Phi dM_k) x0
                df = np.einsum("j,jm,kml,l->k", m.c, self.dphi[p], mats, x0) + np.einsum(
                    "j,jm,kml,l->k", m.c, m.phi, dmats[p], x0
                )
                rhs[: m.order] += df
            out[p] = scipy.signal.lfilter([1.0], a, rhs)
        return out


@dataclass(frozen=True)
class SpringMassDamper:
    """The nominal (controller's) model family: mass known, ``P = (zeta, omega_n)`` unknown.

    Attributes:
      mass: kg, known to the controller.
    """

    mass: float = 1.0

    def __post_init__(self) -> None:
        if not (math.isfinite(self.mass) and self.mass > 0.0):
            raise ValueError(f"mass must be a positive number of kg, got {self.mass}")

    def continuous(self, params: ArrayLike) -> tuple[Array, Array, Array]:
        """Continuous ``A`` (2 x 2), ``B`` (2,), ``C`` (2,) of eq. (22), B scaled by 1/m."""
        zeta, wn = _as_params(params)
        a = np.array([[0.0, 1.0], [-(wn**2), -2.0 * zeta * wn]])
        return a, np.array([0.0, 1.0 / self.mass]), np.array([1.0, 0.0])

    @staticmethod
    def continuous_derivatives(params: ArrayLike) -> Array:
        """``dA/dP`` (np x 2 x 2); B and C do not depend on P."""
        zeta, wn = _as_params(params)
        return np.array(
            [
                [[0.0, 0.0], [0.0, -2.0 * wn]],
                [[0.0, 0.0], [-2.0 * wn, -2.0 * zeta]],
            ]
        )

    def discretize(
        self, params: ArrayLike, dt: float, *, method: Discretization = "zoh", order: int = 2
    ) -> DiscreteModel:
        """The discrete model at period ``dt`` (s) by ``method`` (eqs. 3-4)."""
        a, b, c = self.continuous(params)
        _check_discretization(dt, method, order)
        m = _augment(a, b)
        f = _series(m * dt, method, order)
        return DiscreteModel(phi=f[:2, :2], theta=f[:2, 2].copy(), c=c, dt=dt)

    def discretize_with_sensitivity(
        self, params: ArrayLike, dt: float, *, method: Discretization = "zoh", order: int = 2
    ) -> Sensitivity:
        """The discrete model and its exact ``dPhi/dP``, ``dTheta/dP`` (Van Loan blocks)."""
        a, b, c = self.continuous(params)
        _check_discretization(dt, method, order)
        m = _augment(a, b)
        s = m.shape[0]
        dmat = self.continuous_derivatives(params)
        dphi = np.empty((2, 2, 2))
        dtheta = np.empty((2, 2))
        f = None
        for p in range(2):
            e = np.zeros_like(m)
            e[:2, :2] = dmat[p]
            big = np.block([[m, e], [np.zeros_like(m), m]]) * dt
            fb = _series(big, method, order)
            f = fb[:s, :s]
            dphi[p] = fb[:2, s : s + 2]
            dtheta[p] = fb[:2, s + 2]
        assert f is not None
        model = DiscreteModel(phi=f[:2, :2], theta=f[:2, 2].copy(), c=c, dt=dt)
        return Sensitivity(model=model, dphi=dphi, dtheta=dtheta)


def _augment(a: Array, b: Array) -> Array:
    n = a.shape[0]
    m = np.zeros((n + 1, n + 1))
    m[:n, :n] = a
    m[:n, n] = b
    return m


def _check_discretization(dt: float, method: str, order: int) -> None:
    if not (math.isfinite(dt) and dt > 0.0):
        raise ValueError(f"dt must be a positive number of seconds, got {dt}")
    if method not in DISCRETIZATIONS:
        raise ValueError(f"discretization must be one of {DISCRETIZATIONS}, got {method!r}")
    if method == "taylor" and not (isinstance(order, int) and order >= 1):
        raise ValueError(f"taylor_order must be an integer >= 1, got {order!r}")
