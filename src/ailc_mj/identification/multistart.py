"""The multi-start search's state (every refinement made so far and the rule that ends the
search) and its global stage: the lowest local minima of a grid (two parameters) or of a
space-filling design (any other number) over the whole box, refined one by one.

See :mod:`~ailc_mj.identification.output_error` for the rules.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from .._types import Array
from .data import IdentificationOptions
from .design import design_points, local_minima, spacing
from .problem import Problem, log_std_errors
from .scaling import Scaling
from .search import Fit, levenberg_marquardt

# A fit this close to a bound (in log P: 0.1 %) does not end the search: the bound may have
# cut off the basin it was descending, or it is a spurious minimum the bound created.
NEAR_BOUND = 1e-3

DISTINCT = 0.02
"""Two end points farther apart than this in some search coordinate (2 % in log P) are
different minima (the radius within which a refinement counts as reaching an earlier end)."""


class Search:
    """The refinements made so far and the rule that ends the search (module docstring)."""

    def __init__(self, prob: Problem, scaling: Scaling, options: IdentificationOptions, nx: int) -> None:
        self.prob, self.scaling, self.options, self.nx = prob, scaling, options, nx
        self.lo, self.hi = scaling.low, scaling.high
        self.k = scaling.size
        self.fits: list[Fit] = []
        self.tried: list[Array] = []
        self.accept_ss = math.inf
        self.sigma2: float | None = None
        self.dof = 1

    def distance(self, theta: Array) -> Array:
        return np.minimum(np.abs(theta[: self.k] - self.lo), np.abs(theta[: self.k] - self.hi))

    def settled(self) -> bool:
        # The search ends at a fit that explains the data, converged, and is determined away
        # from the bounds (by 0.1 % and 2 standard errors in log P); a fit near a bound, too
        # loosely determined to tell, or cut short by the iteration limit may hide a better one.
        if not self.fits:
            return False
        f = min(self.fits, key=lambda f: f.cost)
        if not (2.0 * f.cost <= self.accept_ss and f.converged and f.jacobian is not None):
            return False
        var = self.sigma2 if self.sigma2 is not None else 2.0 * f.cost / self.dof
        se = log_std_errors(f.jacobian, var, np.ones(self.k, bool))
        return bool(np.all(self.distance(f.theta) > np.maximum(NEAR_BOUND, 2.0 * se)))

    def refine(self, s: Array, start: tuple[Array, Array] | None = None) -> None:
        """Refine from ``s`` (unless tried before); ``start``: the residual and Jacobian at ``s``
        (no initial states estimated), when known."""
        if any(np.max(np.abs(s - t)) < 1e-6 for t in self.tried):
            return
        self.tried.append(s)
        prob = self.prob
        x0_start = prob.profile_cost(self.scaling.to_params(s))[1] if prob.estimate_x0 else np.zeros(0)
        # Once a fit explains the data, a refinement still 10x above it after 8 iterations is
        # abandoned: it would not become the result, and descending slowly it costs most.
        # A refinement that reaches (2 % in log P) where an earlier one ended, no lower, is
        # stopped: it is descending into the same minimum.
        # (Not when checking uniqueness: there a refinement may end at a second explaining fit.)
        best = min((f.cost for f in self.fits), default=math.inf)
        cut = 2.0 * best <= self.accept_ss and not self.options.check_uniqueness
        abandon = 10.0 * best if cut else math.inf
        known = [(f.theta[: self.k], f.cost) for f in self.fits]
        theta0 = np.concatenate([s, x0_start])
        self.fits.append(
            levenberg_marquardt(
                prob, theta0, self.lo, self.hi, self.nx, self.options, abandon=abandon, known=known, start=start
            )
        )
        self._keep_best_jacobian()

    def _keep_best_jacobian(self) -> None:
        """Drop the Jacobian of every fit but the best (the first of least cost, the one
        :meth:`settled` and the result read): only that one is ever read again, and each is
        (rows x parameters) numbers: 92 MiB for the arm at N = 1e6, one per refinement."""
        best = min(self.fits, key=lambda f: f.cost)
        for i, f in enumerate(self.fits):
            if f is not best and f.jacobian is not None:
                self.fits[i] = replace(f, jacobian=None, theta_jacobian=None)

    def explaining_alternatives(self, best: Fit, se: Array, margin: float) -> list[Fit]:
        """The converged fits other than ``best`` that explain the data as well: below the
        accept threshold and within ``margin`` of its cost (a difference the data cannot
        tell from noise, or rounding), and elsewhere: more than ``DISTINCT`` and 10 standard
        errors ``se`` (search coordinates, at ``best``) away from it in some coordinate. Two
        such fits are two parameter sets the data cannot tell apart."""
        out = []
        for f in self.fits:
            if f is best or not f.converged or not 2.0 * f.cost <= self.accept_ss:
                continue
            if f.cost - best.cost > margin:
                continue
            gap = np.abs(f.theta[: self.k] - best.theta[: self.k])
            if np.any(gap > np.maximum(DISTINCT, 10.0 * np.nan_to_num(se, nan=0.0))):
                out.append(f)
        return out

    def near_a_fit(self, s: Array, cell: Array) -> bool:
        """Whether ``s`` lies within half a ``cell`` (per coordinate) of an earlier fit's end."""
        return any(np.all(np.abs(s - f.theta[: self.k]) < 0.5 * cell) for f in self.fits)


def grid_stage(search: Search, options: IdentificationOptions, *, exhaustive: bool = False) -> None:
    """Two parameters: the grid's lowest local minima (no higher than their 8 neighbours);
    ``exhaustive``: all ``grid_starts`` of them, not stopping at a settling fit."""
    g = options.grid_size
    if g == 0:
        return
    lo, hi, scaling, prob = search.lo, search.hi, search.scaling, search.prob
    axes = [np.linspace(lo[i], hi[i], g) for i in range(2)]
    costs = np.array([[prob.profile_cost(scaling.to_params(np.array([a, b])))[0] for b in axes[1]] for a in axes[0]])
    padded = np.pad(costs, 1, constant_values=np.inf)
    neighbours = np.min(
        [padded[1 + di : 1 + di + g, 1 + dj : 1 + dj + g] for di in (-1, 0, 1) for dj in (-1, 0, 1) if di or dj],
        axis=0,
    )
    minima = np.argwhere(np.isfinite(costs) & (costs <= neighbours))
    minima = minima[np.argsort(costs[minima[:, 0], minima[:, 1]], kind="stable")]
    cell = (hi - lo) / (g - 1)
    used = 0
    for i, j in minima:
        if used >= options.grid_starts:
            break
        s = np.array([axes[0][i], axes[1][j]])
        # a grid minimum inside the basin an earlier refinement ended in adds nothing
        if search.near_a_fit(s, cell):
            continue
        used += 1
        search.refine(s)
        if not exhaustive and search.settled():
            break


def design_stage(search: Search, options: IdentificationOptions, *, exhaustive: bool = False) -> None:
    """Any other number of parameters: the Halton design's lowest local minima;
    ``exhaustive``: ``design_starts`` refinements (after the local minima, the lowest other
    points), not stopping at a settling fit."""
    count = options.design_points
    if count == 0:
        return
    lo, hi, scaling, prob = search.lo, search.hi, search.scaling, search.prob
    points = design_points(lo, hi, count)
    costs = np.array([prob.profile_cost(scaling.to_params(s))[0] for s in points])
    cell = (hi - lo) * spacing(count, search.k)
    used = 0
    order = local_minima(points, costs, lo, hi)
    if exhaustive:  # then the other points, lowest first, until design_starts have been refined
        rest = np.argsort(np.where(np.isfinite(costs), costs, np.inf), kind="stable")
        order = np.concatenate([order, rest[~np.isin(rest, order) & np.isfinite(costs[rest])]])
    for i in order:
        if used >= options.design_starts:
            break
        if search.near_a_fit(points[i], cell):
            continue
        used += 1
        search.refine(points[i])
        if not exhaustive and search.settled():
            break


__all__ = ["DISTINCT", "NEAR_BOUND", "Search", "design_stage", "grid_stage"]
