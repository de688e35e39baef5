"""The output-error problem of stacked trials: residuals, Jacobian and profile cost in
``theta = (s, x0s)`` (``s`` the search coordinates of P, ``log P`` by default), and the small
least-squares solvers they use."""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import cast

import numpy as np
from numpy.typing import NDArray

from .._types import Array
from ..model import DiscreteModel, Method, ModelFamily, Sensitivity
from .data import TrialData
from .scaling import Scaling

MODEL_PRECISION = 1e-12
"""Relative precision to which the nominal model reproduces an exact output (used to tell
rounding from progress: :meth:`Problem.resolution`)."""


class Problem:
    """Residuals and Jacobian of the stacked trials in ``theta = (s, x0s)``.

    ``s`` are the search coordinates of P (:class:`~ailc_mj.identification.scaling.Scaling`:
    ``log P`` for the slider), ``x0s`` one initial state (n,) per trial when estimated. MIMO
    outputs are stacked sample-major (``Y.ravel()``), each output weighted by ``weights``
    (p,) when given (sensor noise that differs between outputs), so the residual is one
    vector of ``n_obs = sum N p`` entries.
    """

    def __init__(
        self,
        trials: Sequence[TrialData],
        family: ModelFamily,
        dt: float,
        method: Method,
        order: int,
        estimate_x0: bool,
        *,
        scaling: Scaling | None = None,
        n_states: int = 2,
        weights: Array | None = None,
    ) -> None:
        self.trials = trials
        self.family = family
        self.dt = dt
        self.method = method
        self.order = order
        self.estimate_x0 = estimate_x0
        self.n_par = len(family.param_names) if scaling is None else scaling.size
        self.scaling = scaling
        self.n_states = n_states
        self.weights = weights
        self._y = [self._weigh(t.y.reshape(-1) if t.y.ndim > 1 else t.y, t.y.shape) for t in trials]
        self.n_obs = sum(y.shape[0] for y in self._y)
        self.y_ss = sum(float(y @ y) for y in self._y)
        """The (weighted) measured outputs' sum of squares."""
        self.y_norm = math.sqrt(self.y_ss)

    def _weigh(self, flat: Array, shape: tuple[int, ...]) -> Array:
        """A stacked output or residual (N p,) weighted per output (no-op without weights)."""
        if self.weights is None or len(shape) == 1:
            return flat
        return (flat.reshape(shape) * self.weights).reshape(-1)

    def params(self, theta: Array) -> Array:
        """``P`` (np,) of ``theta``."""
        s = theta[: self.n_par]
        return np.exp(s) if self.scaling is None else self.scaling.to_params(s)

    def _dparams(self, p: Array) -> Array:
        return p if self.scaling is None else self.scaling.derivative(p)

    def resolution(self, cost: float) -> float:
        """Smallest change of ``cost`` the model can resolve.

        The model reproduces an exact output to a relative precision ``MODEL_PRECISION``: an
        output error ``eps |Y|`` moves ``1/2 |r|^2`` by up to ``eps |Y| |r| + 1/2 (eps |Y|)^2``.
        Below that, cost differences are rounding, and no step can be shown to gain.
        """
        e = MODEL_PRECISION * self.y_norm
        return e * math.sqrt(2.0 * max(cost, 0.0)) + 0.5 * e * e

    def _x0s(self, theta: Array) -> list[Array | None]:
        if self.estimate_x0:
            k, nx = self.n_par, self.n_states
            return [theta[k + nx * j : k + nx * (j + 1)] for j in range(len(self.trials))]
        return [t.x0 for t in self.trials]

    def _residual_of(self, model: DiscreteModel, t: TrialData, y: Array, x0: Array | None) -> Array:
        yhat = model.simulate(t.u, x0)
        if yhat.ndim == 1:
            return yhat - y
        return self._weigh(yhat.reshape(-1), yhat.shape) - y

    def residual(self, theta: Array) -> Array:
        """``yhat(theta) - y`` of the stacked trials (n_obs,)."""
        model = self.family.discretize(self.params(theta), self.dt, method=self.method, order=self.order)
        pairs = zip(self.trials, self._y, self._x0s(theta), strict=True)
        with np.errstate(over="ignore", invalid="ignore"):
            return np.concatenate([self._residual_of(model, t, y, x0) for t, y, x0 in pairs])

    def cost(self, theta: Array) -> float:
        """``1/2 |r(theta)|^2`` (unweighted), inf when the model output overflows."""
        model = self.family.discretize(self.params(theta), self.dt, method=self.method, order=self.order)
        total = 0.0
        with np.errstate(over="ignore", invalid="ignore"):
            for t, y, x0 in zip(self.trials, self._y, self._x0s(theta), strict=True):
                r = self._residual_of(model, t, y, x0)
                total += 0.5 * float(r @ r)
        return total if math.isfinite(total) else math.inf

    def _free_basis(self, model: DiscreteModel, n: int) -> list[Array]:
        """The free responses to each unit initial state, stacked and weighted (n_states of them)."""
        out = []
        for k in range(self.n_states):
            f = model.free_response(np.eye(self.n_states)[k], n)
            out.append(f if f.ndim == 1 else self._weigh(f.reshape(-1), f.shape))
        return out

    def residual_and_jacobian(self, theta: Array) -> tuple[Array, Array]:
        res, sens = self.residual_and_sensitivity(theta)
        return res, self.jacobian(theta, sens)

    def residual_and_sensitivity(self, theta: Array) -> tuple[Array, Sensitivity]:
        """The residual (n_obs,) of the model linearized at ``theta``, and that linearization
        (its Jacobian: :meth:`jacobian`, computed only when needed)."""
        sens = self.family.discretize_with_sensitivity(
            self.params(theta), self.dt, method=self.method, order=self.order
        )
        res = np.empty(self.n_obs)
        row = 0
        for t, y, x0 in zip(self.trials, self._y, self._x0s(theta), strict=True):
            n = y.shape[0]
            res[row : row + n] = self._residual_of(sens.model, t, y, x0)
            row += n
        return res, sens

    def jacobian(self, theta: Array, sens: Sensitivity) -> Array:
        """The Jacobian (n_obs x len(theta)) at ``theta``, from its :meth:`residual_and_sensitivity`."""
        p = self.params(theta)
        ntheta, k = theta.shape[0], self.n_par
        dp = self._dparams(p)
        jac = np.zeros((self.n_obs, ntheta))
        row = 0
        for j, (t, y, x0) in enumerate(zip(self.trials, self._y, self._x0s(theta), strict=True)):
            n = y.shape[0]
            gamma = sens.output(t.u, None, x0)
            # chain rule to the search coordinates: d/dlog p = p d/dp
            if gamma.ndim == 2:
                jac[row : row + n, :k] = (gamma * dp[:, None]).T
            else:
                shape = gamma.shape[1:]
                for i in range(k):  # column by column: the same values, no (n x k) temporary
                    jac[row : row + n, i] = self._weigh(gamma[i].reshape(-1), shape) * dp[i]
            if self.estimate_x0:
                nx, steps = self.n_states, t.u.shape[0]
                for c, f in enumerate(self._free_basis(sens.model, steps)):
                    jac[row : row + n, k + nx * j + c] = f
            row += n
        return jac

    def profile_cost(self, p: Array) -> tuple[float, Array]:
        """Cost at ``p`` with the initial states solved by linear least squares if unknown."""
        model = self.family.discretize(p, self.dt, method=self.method, order=self.order)
        cost = 0.0
        x0s = []
        with np.errstate(over="ignore", invalid="ignore"):
            for t, y in zip(self.trials, self._y, strict=True):
                r = -self._residual_of(model, t, y, None if self.estimate_x0 else t.x0)
                if self.estimate_x0:
                    basis = self._free_basis(model, t.u.shape[0])
                    x0 = least_squares(basis, r)
                    if x0 is None:
                        x0 = cast(Array, np.linalg.lstsq(np.stack(basis, axis=1), r, rcond=None)[0])  # numpy: floating
                    for c, f in enumerate(basis):
                        r = r - x0[c] * f
                    x0s.append(x0)
                cost += 0.5 * float(r @ r)
        if not math.isfinite(cost):
            cost = math.inf
        return cost, np.concatenate(x0s) if x0s else np.zeros(0)


def log_std_errors(jac: Array, var: float, free: NDArray[np.bool_]) -> Array:
    """Standard errors of the search coordinates (np,) (``log P`` for the slider) from
    ``var (J^T J)^-1``, ``J`` the Jacobian in ``theta = (s, x0s)``, over the coordinates that
    are ``free`` (np,) and all x0 columns (a held coordinate is fixed, so the others' errors
    are conditional on it); NaN for the held ones, or all when the information is singular."""
    k = free.shape[0]
    keep = np.concatenate([free, np.ones(jac.shape[1] - k, dtype=bool)])
    out = np.full(k, np.nan)
    if not np.any(free):
        return out
    # all columns kept: the Jacobian itself, not a copy (2N x p numbers: 96 MB for the arm at
    # N = 1e6; the product is the same one either way)
    j = jac if keep.all() and jac.flags.c_contiguous else jac[:, keep]
    try:
        cov = var * np.linalg.inv(j.T @ j)
    except np.linalg.LinAlgError:
        return out
    out[np.flatnonzero(free)] = np.sqrt(np.clip(np.diag(cov)[: int(np.sum(free))], 0.0, None))
    return out


def least_squares(columns: Sequence[Array], rhs: Array) -> Array | None:
    """``argmin |A x - rhs|`` for ``A`` with the given columns, or None if A is rank deficient.

    Classical Gram-Schmidt applied twice ("twice is enough": orthogonal to rounding, as
    accurate as Householder QR) on the few long columns, which is cheaper than LAPACK's
    least squares on an N x 4 matrix here, and keeps the accuracy the normal equations
    would lose (the columns of these fits are nearly collinear).
    """
    k, n = len(columns), rhs.shape[0]
    q = np.empty((k, n))
    r = np.zeros((k, k))
    for j, a in enumerate(columns):
        v = np.array(a, dtype=np.float64)
        norm0 = float(np.linalg.norm(v))
        if not (math.isfinite(norm0) and norm0 > 0.0):
            return None
        for _ in range(2):
            c = q[:j] @ v
            r[:j, j] += c
            v -= c @ q[:j]
        r[j, j] = float(np.linalg.norm(v))
        if r[j, j] <= 1e-13 * norm0:
            return None
        q[j] = v / r[j, j]
    return cast(Array, np.linalg.solve(r, q @ rhs))  # numpy types solve() as floating


__all__ = ["MODEL_PRECISION", "Problem", "least_squares", "log_std_errors"]
