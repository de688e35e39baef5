"""One refinement of the output-error search: box-constrained Levenberg-Marquardt in the
search coordinates (log P by default) that never ends above its start."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from .._types import Array
from .data import IdentificationOptions
from .problem import Problem


@dataclass(frozen=True)
class Fit:
    """One refinement: where it started and ended (unweighted costs)."""

    start_cost: float
    cost: float
    theta: Array
    iterations: int
    converged: bool
    jacobian: Array | None = None  # at theta_jacobian, the last point linearized
    theta_jacobian: Array | None = None


def levenberg_marquardt(
    prob: Problem,
    theta: Array,
    lo: Array,
    hi: Array,
    nx: int,
    options: IdentificationOptions,
    *,
    abandon: float = math.inf,
    known: Sequence[tuple[Array, float]] = (),
    start: tuple[Array, Array] | None = None,
) -> Fit:
    """Box-constrained Levenberg-Marquardt on ``1/2 |r|^2``, never ending above its start.

    Every candidate is evaluated before it is taken and taken only if its cost is no higher,
    so the returned cost is <= the start's. Coordinates on a bound whose gradient points out
    of the box are held (the active set); the others take the undamped Gauss-Newton step
    first, then damped ones ``(H_ff + mu diag H_ff) s_f = -g_f`` (Marquardt's scaling,
    Nielsen's update of mu), each kept in the box by :func:`box_step`. Converged when the
    undamped step predicts a decrease below 1e-12 of the cost, moves the parameters by less than
    ``step_tolerance``, or no step can be resolved from rounding. A run still above
    ``abandon`` after 8 iterations, or within 0.02 (in the search coordinates) of a ``known``
    end point ``(s, cost)`` and no lower, stops (not converged). ``lo``, ``hi`` are the box of
    the model's parameters; the last ``nx`` entries of ``theta`` (initial states) are free.
    ``start``: the residual and Jacobian at ``theta`` (inside the box), when the caller has
    them already (:func:`~ailc_mj.identification.identify` judges the current estimate by them).
    """
    k = lo.shape[0]  # the model's parameters; the rest of theta are initial states
    lower = np.concatenate([lo, np.full(nx, -np.inf)])
    upper = np.concatenate([hi, np.full(nx, np.inf)])
    theta = np.clip(theta, lower, upper)
    res, jac = prob.residual_and_jacobian(theta) if start is None else start
    theta_j = theta
    with np.errstate(over="ignore", invalid="ignore"):
        cost = 0.5 * float(res @ res)
    if not math.isfinite(cost):
        return Fit(math.inf, math.inf, theta, 0, True)
    start_cost = cost
    mu, nu = 1e-3, 2.0
    for it in range(1, options.max_iterations + 1):
        if (it > 8 and cost > abandon) or any(np.max(np.abs(theta[:k] - t)) < 0.02 and cost >= c for t, c in known):
            return Fit(start_cost, cost, theta, it, False, jac, theta_j)  # abandoned (see identify)
        hess = jac.T @ jac
        grad = jac.T @ res
        held = ((theta <= lower) & (grad > 0.0)) | ((theta >= upper) & (grad < 0.0))
        free = ~held
        if not np.any(free):
            return Fit(start_cost, cost, theta, it, True, jac, theta_j)  # a corner with the gradient pointing out
        resolution = prob.resolution(cost)
        # Convergence is judged on the undamped Gauss-Newton step: its predicted decrease is
        # what any step can gain to second order. (The damped step's is not: a large mu
        # shrinks it along a flat valley long before the valley's minimum.)
        newton = -np.linalg.lstsq(hess[np.ix_(free, free)], grad[free], rcond=None)[0]
        predicted_gn = -0.5 * float(grad[free] @ newton)
        small = np.max(np.abs(newton[: int(np.sum(free[:k]))]), initial=0.0) < options.step_tolerance
        s_gn = box_step(hess, grad, theta, lower, upper, free, 0.0)
        if predicted_gn <= 1e-12 * cost or cost <= prob.resolution(0.0) or small:
            # the last (tiny) step is the quadratically convergent refinement: kept if no worse
            cand = np.clip(theta + s_gn, lower, upper)
            new_cost = prob.cost(cand)
            if new_cost <= cost:
                return Fit(start_cost, new_cost, cand, it, True, jac, theta_j)
            return Fit(start_cost, cost, theta, it, True, jac, theta_j)
        # The undamped step first: along a flat valley it is the one that makes progress
        # (a damping mu >> the valley's curvature shrinks the step there to nothing); then
        # damped steps with mu growing until one lowers the cost.
        step, damped = s_gn, False
        while True:
            cand = np.clip(theta + step, lower, upper)
            actual = cand - theta
            predicted = -float(grad @ actual + 0.5 * actual @ hess @ actual)
            new_cost = prob.cost(cand)
            if new_cost <= cost and np.any(actual != 0.0):
                break
            if damped and predicted_gn <= resolution:
                # steps fail though even the undamped one promised less than the model can
                # resolve: the cost is at its rounding floor
                return Fit(start_cost, cost, theta, it, True, jac, theta_j)
            if damped:
                mu *= nu
                nu *= 2.0
                if mu > 1e12:  # no descent direction left: a (local) minimum
                    return Fit(start_cost, cost, theta, it, True, jac, theta_j)
            step, damped = box_step(hess, grad, theta, lower, upper, free, mu), True
        if damped:
            # Nielsen's damping update from the gain ratio (actual / predicted decrease)
            ratio = (cost - new_cost) / predicted if predicted > 0.0 else 0.0
            mu = max(mu * max(1.0 / 3.0, 1.0 - (2.0 * ratio - 1.0) ** 3), 1e-12)
            nu = 2.0
        theta = cand
        cost = new_cost
        if cost == 0.0:
            return Fit(start_cost, cost, theta, it, True, jac, theta_j)
        res, jac = prob.residual_and_jacobian(theta)
        theta_j = theta
    return Fit(start_cost, cost, theta, options.max_iterations, False, jac, theta_j)


def box_step(
    hess: Array, grad: Array, theta: Array, lower: Array, upper: Array, free: NDArray[np.bool_], mu: float
) -> Array:
    """The damped Gauss-Newton step ``(H + mu diag H) s = -g`` on the ``free`` coordinates, kept in the box.

    A coordinate the step would carry out of the box is moved onto the bound and held there,
    and the step of the others is solved again given that move (the Newton step of the
    problem restricted to the face it hit); repeated until the step stays inside. Clipping
    the first step instead would keep the other coordinates' moves, which assumed the
    held one moves freely: a worse step, and near a bound a stall.
    """
    step = np.zeros_like(theta)
    free = free.copy()
    for _ in range(theta.shape[0]):
        if not np.any(free):
            break
        h = hess[np.ix_(free, free)]
        g = grad[free] + hess[np.ix_(free, ~free)] @ step[~free]
        lhs = h + mu * np.diag(np.maximum(np.diag(h), 1e-300)) if mu > 0.0 else h
        step[free] = -np.linalg.lstsq(lhs, g, rcond=None)[0]
        new = theta + step
        out = free & ((new < lower) | (new > upper))
        if not np.any(out):
            break
        step[out] = np.clip(new[out], lower[out], upper[out]) - theta[out]
        free &= ~out
    return step


__all__ = ["Fit", "box_step", "levenberg_marquardt"]
