"""Output-error identification of ``P = (zeta, omega_n)`` from measured trials (eqs. 15-20).

Cost, summed over the trials used (READING.md)::

    J(P) = 1/2 sum_trials sum_i (yhat_i(P) - y_i)^2 / sigma^2

``yhat`` is the nominal model's output for the measured input (and initial state),
``sigma`` the sensor-noise standard deviation (the paper's ``R``, here ``Rn = sigma^2``;
any positive constant gives the same minimizer). The minimizer is found by
Levenberg-Marquardt, i.e. the paper's Gauss-Newton step (eq. 16, Hessian approximated by
``sum gamma^T Rn^-1 gamma``) with a damping term that makes every accepted step lower J.
The output sensitivities ``gamma = dyhat/dP`` are exact (:meth:`Sensitivity.output`).

Two choices make it usable under *large* uncertainty:

- It works in ``log P`` inside the known box bounds: the parameters span decades, and a
  step in log space is scale-free and keeps them positive. Steps are clipped to the box.
- It is global within the bounds. The output-error cost has local minima (from the paper's
  case-1 start ``[5, 5]`` a local Gauss-Newton walks away from the truth), so the search
  starts from several points and keeps the lowest cost: the current estimate; the
  equation-error (ARX) least-squares fit ``y(i+2) + a1 y(i+1) + a2 y(i) = b1 u(i+1) + b2 u(i)``
  mapped back to continuous poles (exact for noise-free ZOH data, biased under noise);
  and the best point of a log-spaced grid over the bounds.

An unknown initial state can be estimated jointly (one ``x0`` per trial): the output is
linear in ``x0``, so it enters Levenberg-Marquardt as extra parameters and is solved by
linear least squares at each grid point.
"""

from __future__ import annotations

import enum
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from .model import Array, Discretization, SpringMassDamper


class IdStatus(enum.Enum):
    """Outcome of one identification."""

    CONVERGED = "converged"
    MAX_ITERATIONS = "max_iterations"
    NO_INFORMATION = "no_information"

    @property
    def message(self) -> str:
        return _ID_MESSAGES[self]


_ID_MESSAGES = {
    IdStatus.CONVERGED: "estimate converged",
    IdStatus.MAX_ITERATIONS: (
        "stopped at the iteration limit before the step became negligible; try increasing identification max_iterations"
    ),
    IdStatus.NO_INFORMATION: (
        "the data carry no information about the parameters (zero input and zero "
        "initial state give zero output); the estimate is left unchanged"
    ),
}


@dataclass(frozen=True, eq=False)
class TrialData:
    """One measured trial, in the convention of :mod:`ailc_mj.lifted`.

    Attributes:
      u: input ``U`` (N,), N.
      y: measured output ``Y = [y(1) .. y(N)]`` (N,), m.
      x0: initial state (2,) if known; ignored when the initial state is estimated.
    """

    u: Array
    y: Array
    x0: Array | None = None


@dataclass(frozen=True)
class IdentificationOptions:
    """Settings of the output-error search.

    Attributes:
      zeta_bounds, omega_n_bounds: the known parameter box (lo, hi), both > 0.
      noise_std: sensor-noise standard deviation in m for the weighting and the standard
        errors; ``None`` or 0 estimates the residual variance from the fit instead.
      estimate_x0: fit an unknown initial state per trial jointly with P.
      max_iterations: Levenberg-Marquardt iterations per start.
      step_tolerance: stop when the step in log P is below this.
      grid_size: points per axis of the global log grid (0 disables the grid).
    """

    zeta_bounds: tuple[float, float] = (1e-3, 20.0)
    omega_n_bounds: tuple[float, float] = (1e-3, 20.0)
    noise_std: float | None = None
    estimate_x0: bool = False
    max_iterations: int = 60
    step_tolerance: float = 1e-8
    grid_size: int = 7

    def __post_init__(self) -> None:
        for name in ("zeta_bounds", "omega_n_bounds"):
            lo, hi = getattr(self, name)
            if not (0.0 < lo < hi and math.isfinite(hi)):
                raise ValueError(f"{name} must be (lo, hi) with 0 < lo < hi, got ({lo}, {hi})")
        if self.noise_std is not None and not self.noise_std >= 0.0:
            raise ValueError(f"noise_std must be >= 0, got {self.noise_std}")
        if self.max_iterations < 1:
            raise ValueError(f"max_iterations must be >= 1, got {self.max_iterations}")

    @property
    def lower(self) -> Array:
        return np.array([self.zeta_bounds[0], self.omega_n_bounds[0]])

    @property
    def upper(self) -> Array:
        return np.array([self.zeta_bounds[1], self.omega_n_bounds[1]])


@dataclass(frozen=True, eq=False)
class Identification:
    """Result of :func:`identify`.

    Attributes:
      params: estimate ``(zeta, omega_n)`` (2,).
      std_errors: standard errors of ``params`` (2,), from the Gauss-Newton covariance
        ``sigma^2 (gamma^T gamma)^-1``; NaN when the data carry no information.
      x0: estimated initial states (trials x 2), or None when x0 was known.
      cost: ``J`` at the estimate (weighted by ``1/sigma^2`` when sigma is known).
      rms_residual: RMS of ``yhat - y`` at the estimate, m.
      iterations: Levenberg-Marquardt iterations of the start that won.
      starts: how many starts were refined.
      status: outcome, with ``status.message`` saying what to do.
    """

    params: Array
    std_errors: Array
    x0: Array | None
    cost: float
    rms_residual: float
    iterations: int
    starts: int
    status: IdStatus


class _Problem:
    """Residuals and Jacobian of the stacked trials in ``theta = (log zeta, log wn, x0s)``."""

    def __init__(
        self,
        trials: Sequence[TrialData],
        family: SpringMassDamper,
        dt: float,
        method: Discretization,
        order: int,
        estimate_x0: bool,
    ) -> None:
        self.trials = trials
        self.family = family
        self.dt = dt
        self.method = method
        self.order = order
        self.estimate_x0 = estimate_x0
        self.n_obs = sum(t.y.shape[0] for t in trials)
        # The cost of a perfect model is not zero but rounding: the filters reproduce the
        # plant's output to ~1e-12 relative (measured), so below this nothing is to be won.
        self.cost_floor = 0.5 * (1e-12) ** 2 * sum(float(t.y @ t.y) for t in trials)

    def _x0s(self, theta: Array) -> list[Array | None]:
        if self.estimate_x0:
            return [theta[2 + 2 * j : 4 + 2 * j] for j in range(len(self.trials))]
        return [t.x0 for t in self.trials]

    def residual(self, theta: Array) -> Array:
        model = self.family.discretize(np.exp(theta[:2]), self.dt, method=self.method, order=self.order)
        pairs = zip(self.trials, self._x0s(theta), strict=True)
        return np.concatenate([model.simulate(t.u, x0) - t.y for t, x0 in pairs])

    def residual_and_jacobian(self, theta: Array) -> tuple[Array, Array]:
        p = np.exp(theta[:2])
        sens = self.family.discretize_with_sensitivity(p, self.dt, method=self.method, order=self.order)
        ntheta = theta.shape[0]
        res = np.empty(self.n_obs)
        jac = np.zeros((self.n_obs, ntheta))
        row = 0
        for j, (t, x0) in enumerate(zip(self.trials, self._x0s(theta), strict=True)):
            n = t.y.shape[0]
            yhat = sens.model.simulate(t.u, x0)
            res[row : row + n] = yhat - t.y
            # chain rule to log parameters: d/dlog p = p d/dp
            jac[row : row + n, :2] = (sens.output(t.u, yhat, x0) * p[:, None]).T
            if self.estimate_x0:
                jac[row : row + n, 2 + 2 * j] = sens.model.free_response([1.0, 0.0], n)
                jac[row : row + n, 3 + 2 * j] = sens.model.free_response([0.0, 1.0], n)
            row += n
        return res, jac

    def profile_cost(self, p: Array) -> tuple[float, Array]:
        """Cost at ``p`` with the initial states solved by linear least squares if unknown."""
        model = self.family.discretize(p, self.dt, method=self.method, order=self.order)
        cost = 0.0
        x0s = []
        for t in self.trials:
            yhat = model.simulate(t.u, None if self.estimate_x0 else t.x0)
            r = t.y - yhat
            if self.estimate_x0:
                n = t.y.shape[0]
                basis = np.stack([model.free_response([1.0, 0.0], n), model.free_response([0.0, 1.0], n)], axis=1)
                x0, *_ = np.linalg.lstsq(basis, r, rcond=None)
                r = r - basis @ x0
                x0s.append(x0)
            cost += 0.5 * float(r @ r)
        return cost, np.concatenate(x0s) if x0s else np.zeros(0)


def arx_initial_estimate(trials: Sequence[TrialData], dt: float) -> Array | None:
    """Equation-error least-squares fit mapped to ``(zeta, omega_n)``, or None if invalid.

    Fits ``y(n) = -a1 y(n-1) - a2 y(n-2) + b1 u(n) + b2 u(n-1)`` (lifted indices, so it needs
    no initial state), then maps the discrete poles ``z`` to ``s = log(z) / dt``.
    """
    rows = []
    rhs = []
    for t in trials:
        y, u = t.y, t.u
        if y.shape[0] < 4:
            continue
        rows.append(np.stack([-y[1:-1], -y[:-2], u[2:], u[1:-1]], axis=1))
        rhs.append(y[2:])
    if not rows:
        return None
    reg = np.concatenate(rows)
    scale = np.linalg.norm(reg, axis=0)
    if np.any(scale == 0.0):
        return None
    coef, *_ = np.linalg.lstsq(reg / scale, np.concatenate(rhs), rcond=None)
    a1, a2 = coef[:2] / scale[:2]
    poles = np.roots([1.0, a1, a2]).astype(complex)
    if np.any(np.abs(poles) <= 0.0) or np.any((poles.imag == 0.0) & (poles.real <= 0.0)):
        return None
    s = np.log(poles) / dt
    if abs(poles[0].imag) > 0.0:
        wn = float(abs(s[0]))
        zeta = float(-s[0].real / wn)
    else:
        prod = float((s[0] * s[1]).real)
        if prod <= 0.0:
            return None
        wn = math.sqrt(prod)
        zeta = float(-(s[0] + s[1]).real / (2.0 * wn))
    if not (math.isfinite(zeta) and math.isfinite(wn) and zeta > 0.0 and wn > 0.0):
        return None
    return np.array([zeta, wn])


def identify(
    trials: Sequence[TrialData],
    *,
    family: SpringMassDamper,
    dt: float,
    initial: ArrayLike,
    options: IdentificationOptions = IdentificationOptions(),
    method: Discretization = "zoh",
    order: int = 2,
) -> Identification:
    """Estimate ``(zeta, omega_n)`` from ``trials`` by the global output-error search.

    Args:
      trials: measured trials (at least one), each ``U`` and ``Y`` of equal length.
      family: the nominal model family (mass known).
      dt: control period, s.
      initial: the current estimate (2,), kept when the data carry no information.
      options: bounds, weighting and search settings.
      method, order: the controller's discretization (the model being fitted).
    """
    if not trials:
        raise ValueError("identify needs at least one trial")
    for j, t in enumerate(trials):
        if t.u.shape != t.y.shape or t.u.ndim != 1:
            raise ValueError(f"trial {j}: U and Y must have the same shape (N,), got {t.u.shape} and {t.y.shape}")
        if not (np.all(np.isfinite(t.u)) and np.all(np.isfinite(t.y))):
            raise ValueError(f"trial {j}: U and Y must be finite")
    initial = np.asarray(initial, dtype=np.float64)
    lo, hi = np.log(options.lower), np.log(options.upper)
    ntr = len(trials)
    nx = 2 * ntr if options.estimate_x0 else 0
    sigma2 = options.noise_std**2 if options.noise_std else None

    # Zero input and a zero *known* initial state give a zero model output for every P:
    # whatever was measured (noise) says nothing about P. With x0 unknown, a free response
    # in the data is information.
    informative = any(
        np.any(t.u != 0.0)
        or (not options.estimate_x0 and t.x0 is not None and np.any(t.x0 != 0.0))
        or (options.estimate_x0 and np.any(t.y != 0.0))
        for t in trials
    )
    if not informative:
        return Identification(
            params=initial.copy(),
            std_errors=np.full(2, np.nan),
            x0=None,
            cost=0.0,
            rms_residual=0.0,
            iterations=0,
            starts=0,
            status=IdStatus.NO_INFORMATION,
        )

    prob = _Problem(trials, family, dt, method, order, options.estimate_x0)

    # Starts, cheapest first: the ARX fit and the current estimate, refined in the order
    # of their cost; the grid is searched only when neither explains the data to the noise
    # level (or, noise-free, to 1e-8 of the output RMS): a local minimum does not.
    y_rms = math.sqrt(sum(float(t.y @ t.y) for t in trials) / prob.n_obs)
    good_rms = 1.2 * options.noise_std if options.noise_std else 1e-8 * y_rms
    candidates: list[Array] = [np.clip(np.log(initial), lo, hi)]
    arx = arx_initial_estimate(trials, dt)
    if arx is not None:
        candidates.append(np.clip(np.log(arx), lo, hi))
    candidates.sort(key=lambda s: prob.profile_cost(np.exp(s))[0])
    if options.grid_size > 0:
        candidates.append(np.array([np.nan, np.nan]))  # placeholder: the grid, if needed

    best_fit: tuple[float, Array, int, bool] | None = None
    tried: list[Array] = []
    for s in candidates:
        if np.isnan(s[0]):
            axes = [np.linspace(lo[i], hi[i], options.grid_size) for i in range(2)]
            s = min(
                (np.array([a, b]) for a in axes[0] for b in axes[1]),
                key=lambda g: prob.profile_cost(np.exp(g))[0],
            )
        if any(np.max(np.abs(s - t)) < 1e-6 for t in tried):
            continue
        tried.append(s)
        x0_start = prob.profile_cost(np.exp(s))[1] if options.estimate_x0 else np.zeros(0)
        fit = _levenberg_marquardt(prob, np.concatenate([s, x0_start]), lo, hi, nx, options)
        if best_fit is None or fit[0] < best_fit[0]:
            best_fit = fit
        if math.sqrt(2.0 * best_fit[0] / prob.n_obs) <= good_rms:
            break
    assert best_fit is not None
    cost_unweighted, theta, iterations, converged = best_fit

    res, jac = prob.residual_and_jacobian(theta)
    dof = max(prob.n_obs - theta.shape[0], 1)
    var = sigma2 if sigma2 is not None else float(res @ res) / dof
    p = np.exp(theta[:2])
    jac_p = jac.copy()
    jac_p[:, :2] /= p  # back from log parameters to P
    info = jac_p.T @ jac_p
    try:
        cov = var * np.linalg.inv(info)
        std = np.sqrt(np.clip(np.diag(cov)[:2], 0.0, None))
    except np.linalg.LinAlgError:
        std = np.full(2, np.nan)
    cost = cost_unweighted / sigma2 if sigma2 is not None else cost_unweighted
    return Identification(
        params=p,
        std_errors=std,
        x0=theta[2:].reshape(ntr, 2) if options.estimate_x0 else None,
        cost=float(cost),
        rms_residual=float(math.sqrt(2.0 * cost_unweighted / prob.n_obs)),
        iterations=iterations,
        starts=len(tried),
        status=IdStatus.CONVERGED if converged else IdStatus.MAX_ITERATIONS,
    )


def _levenberg_marquardt(
    prob: _Problem, theta: Array, lo: Array, hi: Array, nx: int, options: IdentificationOptions
) -> tuple[float, Array, int, bool]:
    """Box-projected Levenberg-Marquardt on ``1/2 |r|^2``; returns (cost, theta, iters, converged)."""
    lower = np.concatenate([lo, np.full(nx, -np.inf)])
    upper = np.concatenate([hi, np.full(nx, np.inf)])
    res, jac = prob.residual_and_jacobian(theta)
    cost = 0.5 * float(res @ res)
    mu = 1e-3
    for it in range(1, options.max_iterations + 1):
        hess = jac.T @ jac
        grad = jac.T @ res
        diag = np.maximum(np.diag(hess), 1e-300)
        while True:
            try:
                step = -np.linalg.solve(hess + mu * np.diag(diag), grad)
            except np.linalg.LinAlgError:
                step = np.zeros_like(theta)
            cand = np.clip(theta + step, lower, upper)
            actual = cand - theta
            # Gauss-Newton's predicted decrease; at the minimum it is at rounding level and
            # no trial evaluation can show a decrease: that is convergence, not failure.
            # The last (tiny) Gauss-Newton step is still taken: near the minimum it is the
            # quadratically convergent refinement, and it costs no evaluation.
            predicted = -float(grad @ actual + 0.5 * actual @ hess @ actual)
            if (
                np.max(np.abs(actual[:2])) < options.step_tolerance
                or predicted <= 1e-12 * cost
                or cost <= prob.cost_floor
            ):
                final = prob.residual(cand)
                return 0.5 * float(final @ final), cand, it, True
            new_res = prob.residual(cand)
            new_cost = 0.5 * float(new_res @ new_res)
            if np.isfinite(new_cost) and new_cost <= cost:
                break
            if predicted <= 1e-6 * cost:
                # a step that promised under a millionth of the cost and failed: the cost
                # is at its rounding floor (plant and model agree to ~1e-9 relative here)
                return cost, theta, it, True
            mu *= 4.0
            if mu > 1e12:
                return cost, theta, it, True  # no descent direction left: a (local) minimum
        small = np.max(np.abs(actual[:2])) < options.step_tolerance
        theta = cand
        decrease = cost - new_cost
        cost = new_cost
        mu = max(mu / 3.0, 1e-12)
        if small or decrease <= 1e-15 * cost or cost == 0.0:
            return cost, theta, it, True
        res, jac = prob.residual_and_jacobian(theta)
    return cost, theta, options.max_iterations, False
