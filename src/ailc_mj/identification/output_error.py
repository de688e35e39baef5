"""Output-error identification of the model's parameters ``P`` (np,) from measured trials (eqs. 15-20).

Cost, summed over the trials used and their outputs (READING.md)::

    J(P) = 1/2 sum_trials sum_i sum_q (yhat_iq(P) - y_iq)^2 / sigma_q^2

``yhat`` is the nominal model's output for the measured input (and initial state),
``sigma_q`` the sensor-noise standard deviation of output q (the paper's ``R``, here
``Rn = sigma^2``; any positive constant gives the same minimizer). The minimizer is found by
Levenberg-Marquardt, i.e. the paper's Gauss-Newton step (eq. 16, Hessian approximated by
``sum gamma^T Rn^-1 gamma``) with a damping term that makes every accepted step lower J.
The output sensitivities ``gamma = dyhat/dP`` are exact (:meth:`Sensitivity.output`).

Three choices make it usable under *large* uncertainty:

- It works in scaled coordinates inside the known box bounds, ``log P`` by default
  (:mod:`~ailc_mj.identification.scaling`): the parameters span decades, and a step in log
  space is scale-free and keeps them positive. Coordinates on a bound whose gradient points
  out of the box are held (an active set); a coordinate a step would carry out of the box is
  moved onto the bound and held, and the others' step solved again. Each iteration tries the
  undamped Gauss-Newton step first (along the flat valleys of this cost it is the step that
  makes progress), then damped ones; convergence is judged on the undamped step's predicted
  decrease.
- No refinement returns worse than it started: a step is taken only when its cost, evaluated,
  is no higher; so every start ends at a cost <= its own, and the result is the lowest cost
  over all starts (``Identification.start_costs`` / ``end_costs`` show it).
- It is global within the bounds. The output-error cost has local minima (from the paper's
  case-1 start ``[5, 5]`` a local Gauss-Newton walks away from the truth). Stage 1 refines,
  cheapest first, the current estimate and, for the slider (a mass-spring-damper of known
  mass in ``(zeta, omega_n)``), the integral equation-error fit
  (:func:`integral_initial_estimate`, linear least squares, barely biased by noise) and the
  discrete equation-error (ARX) fit (:func:`arx_initial_estimate`, exact for noise-free data).
  It stops as soon as a fit *settles* the search: it explains the data to the noise level
  (below), its refinement converged, and it is determined away from the bounds (by 0.1 %
  and by two of its standard errors, in the search coordinates): near a bound the box may
  have cut off a better basin, and a loosely determined fit lies in a flat region that may
  hold a lower point elsewhere. When the current estimate already explains the new data (the
  common case in a loop) it is refined first and alone, and the fits are formed only if it
  does not settle the search. Only then, stage 2 evaluates the cost on starting points over
  the whole box and refines the lowest of their local minima, again stopping at the first
  fit that settles the search: for two parameters a ``grid_size`` x ``grid_size`` grid
  (local minima: no higher than their eight neighbours; ``grid_starts`` refined), for any
  other number a Halton design of ``design_points`` points (no higher than their ``2 np``
  nearest neighbours; ``design_starts`` refined; :mod:`~ailc_mj.identification.design`),
  since a grid's cost grows as ``grid_size^np``. A refinement that cannot become the result
  is cut short: one still 10x above an explaining fit after 8 iterations, or one that
  reaches (0.02 in the search coordinates) the end point of an earlier refinement without
  being lower; a starting point in the cell of an earlier refinement's end is skipped.

The fit is judged against the noise (:class:`IdStatus`):

- Noise known (``noise_std = sigma > 0``, one value or one per output): at the right
  parameters the weighted residual sum of squares is chi-square with ``n_obs - n_params``
  degrees of freedom (``n_obs`` = samples x outputs, ``n_params`` = np, plus n per trial
  when x0 is estimated). Its upper-tail quantiles come from ``scipy.special.chdtri``
  (exact, and already imported with scipy.signal). A fit below the ``accept_tail`` (1e-3)
  quantile ends the search; a best fit above the ``poor_fit_tail`` (1e-6) quantile is
  ``poor_fit``: the truth itself exceeds it once in a million data sets.
- Noise unknown (``noise_std`` None or 0): the residual cannot be judged alone. A residual
  RMS at rounding level (1e-8 of the output RMS) ends the search: nothing lower exists.
  Otherwise both stages always run, so the result is the best fit found over all starts,
  and it is ``poor_fit`` when its residual RMS exceeds ``max_unexplained`` (0.5) times the
  output RMS: the model then explains under 75 % of the output's mean square, which no
  fit worth using does (a noise level that large is not identification but guessing).

A fit that explains the data but along some direction of the parameters does not move the
output (relative sensitivity below ``identifiability_tolerance``: the rank of the information
matrix, :mod:`~ailc_mj.identification.identifiability`) is ``unidentifiable``: the direction
is named, the parameters in it get an infinite standard error, and the estimate is not used
(it is one arbitrary point of a valley). A model can also have several *isolated* exact
solutions (the servo measured at the load angle: two); no local check sees them. With
``check_uniqueness`` the global stage always runs all its refinements (about
``design_starts`` more refinements: for a first identification, not every trial), and two
converged fits that both explain the data, farther apart than 2 % and 10 standard errors,
whose costs differ by less than the likelihood-ratio test's ``accept_tail`` quantile (or
rounding), make the result ``unidentifiable`` too, with every set listed in the detail and
an infinite standard error for the parameters that differ between them.

A fit on a bound (within ``bound_tolerance``, relative), or so loosely determined that a
bound lies within one standard error of it (the interval an interior fit would report
crosses the bound), is ``at_bound`` unless it is poor: a poor fit is reported as poor
wherever it lies (its failing is the news; that it also sits at a bound is then a
symptom), while a good fit at a bound is still a fit, usable, but the box, not the data,
decided that coordinate. Its standard error is NaN: the likelihood is cut off by the
bound and no symmetric interval exists. The other coordinates' standard errors are
conditional on it (the information of the free coordinates alone).

An unknown initial state can be estimated jointly (one ``x0`` per trial): the output is
linear in ``x0``, so it enters Levenberg-Marquardt as extra parameters and is solved by
linear least squares at each start, grid and design point.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import scipy.special
from numpy.typing import ArrayLike

from .._types import Array
from ..model import Method, ModelFamily, Sensitivity
from . import identifiability
from .data import Identification, IdentificationOptions, TrialData
from .initial import arx_initial_estimate, integral_initial_estimate, slider_mass
from .multistart import DISTINCT, NEAR_BOUND, Search, design_stage, grid_stage
from .problem import Problem, log_std_errors
from .search import Fit
from .status import IdStatus


def _check_trials(trials: Sequence[TrialData], m: int, p: int, siso: bool) -> None:
    if not trials:
        raise ValueError("identify needs at least one trial")
    for j, t in enumerate(trials):
        if siso:
            if t.u.shape != t.y.shape or t.u.ndim != 1:
                raise ValueError(f"trial {j}: U and Y must have the same shape (N,), got {t.u.shape} and {t.y.shape}")
        elif t.u.ndim != 2 or t.y.ndim != 2 or t.u.shape != (t.y.shape[0], m) or t.y.shape[1] != p:
            raise ValueError(
                f"trial {j}: U and Y must have shapes (N, {m}) and (N, {p}), got {t.u.shape} and {t.y.shape}"
            )
        if not (np.all(np.isfinite(t.u)) and np.all(np.isfinite(t.y))):
            raise ValueError(f"trial {j}: U and Y must be finite")


def identify(
    trials: Sequence[TrialData],
    *,
    family: ModelFamily,
    dt: float,
    initial: ArrayLike,
    options: IdentificationOptions = IdentificationOptions(),
    method: Method = "zoh",
    order: int = 2,
) -> Identification:
    """Estimate the family's parameters from ``trials`` by the global output-error search.

    Args:
      trials: measured trials (at least one), each ``U`` and ``Y`` of equal length, shaped as
        the family's models take and give them.
      family: the nominal model family (its ``param_names`` fix the order of P).
      dt: control period, s.
      initial: the current estimate (np,), kept when the data carry no information.
      options: bounds (one pair per parameter), scales, weighting and search settings.
      method, order: the controller's discretization (the model being fitted).
    """
    names = tuple(family.param_names)
    if options.n_params != len(names):
        raise ValueError(
            f"the identification's bounds hold {options.n_params} parameters, the family has {len(names)}: {names}"
        )
    scaling = options.scaling
    initial = np.asarray(initial, dtype=np.float64)
    if initial.shape != (len(names),):
        raise ValueError(f"initial must have shape ({len(names)},) (one value per parameter), got {initial.shape}")
    lo, hi = scaling.low, scaling.high
    current = np.clip(scaling.to_coordinates(np.clip(initial, options.lower, options.upper)), lo, hi)
    model0 = family.discretize(scaling.to_params(current), dt, method=method, order=order)
    n_out, n_states = model0.n_outputs, model0.order
    if not trials:
        raise ValueError("identify needs at least one trial")
    _check_trials(trials, model0.n_inputs, n_out, model0.siso)
    k = len(names)
    ntr = len(trials)
    nx = n_states * ntr if options.estimate_x0 else 0
    sig = options.noise_levels(n_out)
    weights = None
    if sig is None:
        sigma2 = None
    elif np.all(sig == sig[0]):
        sigma2 = sig[0] ** 2
    else:
        weights = sig.max() / sig
        sigma2 = float(sig.max()) ** 2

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
            std_errors=np.full(k, np.nan),
            x0=None,
            cost=0.0,
            rms_residual=0.0,
            iterations=0,
            starts=0,
            status=IdStatus.NO_INFORMATION,
            names=names,
        )

    prob = Problem(
        trials, family, dt, method, order, options.estimate_x0, scaling=scaling, n_states=n_states, weights=weights
    )
    n_obs = prob.n_obs
    dof = max(n_obs - k - nx, 1)
    y_ss = prob.y_ss
    # Sum-of-squares thresholds (unweighted): below `accept` the search stops; above `poor`
    # the best fit is poor_fit (module docstring).
    if sigma2 is not None:
        accept_ss = sigma2 * float(scipy.special.chdtri(dof, options.accept_tail))
        poor_ss = sigma2 * float(scipy.special.chdtri(dof, options.poor_fit_tail))
    else:
        accept_ss = 1e-16 * y_ss
        poor_ss = options.max_unexplained**2 * y_ss

    search = Search(prob, scaling, options, nx)
    search.accept_ss, search.sigma2, search.dof = accept_ss, sigma2, dof

    # Stage 1: the current estimate and (slider) the two equation-error fits, cheapest first.
    # When the current estimate already explains the new data (the common case in a loop),
    # it is refined alone first, and the fits are formed only if that does not settle it.
    # With x0 known, the current estimate is judged by the residual its refinement starts
    # from (the linearization's model; its Jacobian follows only if it is refined), not by a
    # separate evaluation of the cost.
    start: tuple[Array, Sensitivity] | None = None
    if options.estimate_x0:
        current_cost = prob.profile_cost(scaling.to_params(current))[0]
    else:
        start = prob.residual_and_sensitivity(current)
        with np.errstate(over="ignore", invalid="ignore"):
            current_cost = 0.5 * float(start[0] @ start[0])
        if not math.isfinite(current_cost):
            current_cost = math.inf

    def first() -> tuple[Array, Array] | None:  # the refinement's start at the current estimate
        return None if start is None else (start[0], prob.jacobian(current, start[1]))

    near = np.minimum(np.abs(current - lo), np.abs(current - hi)) < NEAR_BOUND
    warm = 2.0 * current_cost <= accept_ss and not np.any(near)
    if warm:
        search.refine(current, first())
    if not search.settled():
        local: list[tuple[float, Array]] = [(current_cost, current)]
        mass = slider_mass(family)
        if mass is not None:
            iee = integral_initial_estimate(trials, dt, mass, lower=options.lower, upper=options.upper)
            for guess in (iee, arx_initial_estimate(trials, dt)):
                if guess is not None:
                    s = np.clip(scaling.to_coordinates(guess), lo, hi)
                    local.append((prob.profile_cost(scaling.to_params(s))[0], s))
        for _, s in sorted(local, key=lambda c: c[0]):
            if s is current and warm:
                continue  # refined above
            search.refine(s, first() if s is current else None)
            if search.settled():
                break

    # Stage 2: the lowest local minima over the whole box, when stage 1 did not settle it.
    # With check_uniqueness, all of its refinements run, whatever was found (module docstring).
    if options.check_uniqueness or not search.settled():
        stage = grid_stage if k == 2 else design_stage
        stage(search, options, exhaustive=options.check_uniqueness)

    return _result(search, options, names, sigma2, y_ss, poor_ss, ntr, n_states)


def _result(
    search: Search,
    options: IdentificationOptions,
    names: tuple[str, ...],
    sigma2: float | None,
    y_ss: float,
    poor_ss: float,
    ntr: int,
    n_states: int,
) -> Identification:
    """The best fit, its status and standard errors (module docstring)."""
    prob, scaling, k = search.prob, search.scaling, search.k
    fits = search.fits
    best = min(fits, key=lambda f: f.cost)
    theta = best.theta
    ss = 2.0 * best.cost

    # the Jacobian of the last linearization serves when it was taken at the estimate, or a
    # converged step (< 1e-6 in log P) away from it
    if (
        best.jacobian is not None
        and best.theta_jacobian is not None
        and np.max(np.abs(best.theta_jacobian - theta)) < 1e-6
    ):
        jac = best.jacobian
    else:
        jac = prob.residual_and_jacobian(theta)[1]
    var = sigma2 if sigma2 is not None else ss / search.dof
    # At a bound: on it (to bound_tolerance), or so loosely determined that it lies within
    # one standard error (the interval the interior formula would report crosses the bound).
    tol = math.log1p(options.bound_tolerance)
    se_log = log_std_errors(jac, var, np.ones(k, bool))
    at_bound = (search.distance(theta) <= tol) | (search.distance(theta) <= se_log)
    p = scaling.clip_params(theta[:k])
    ident = identifiability.check(jac, k, options.identifiability_tolerance)
    others: list[Fit] = []
    if options.check_uniqueness and best.converged:
        # equally good: a cost difference below the likelihood-ratio test's accept_tail quantile
        # (chi-square, k degrees of freedom), or below the model's resolution
        margin = max(0.5 * var * float(scipy.special.chdtri(k, options.accept_tail)), prob.resolution(best.cost))
        others = search.explaining_alternatives(best, se_log, margin)
    detail = ""
    if ss > poor_ss:
        status = IdStatus.POOR_FIT
    elif not ident.identifiable:
        status = IdStatus.UNIDENTIFIABLE
        detail = ident.message(names, scaling)
    elif others:
        status = IdStatus.UNIDENTIFIABLE
        sets = [scaling.clip_params(f.theta[:k]) for f in [best, *others]]
        detail = f"{len(sets)} distinct parameter sets explain the data: " + "; ".join(
            "(" + ", ".join(f"{n} = {v:.6g}" for n, v in zip(names, ps, strict=True)) + ")" for ps in sets
        )
        # a parameter that differs between them is not determined by the data
        differs = np.any([np.abs(f.theta[:k] - theta[:k]) > DISTINCT for f in others], axis=0)
        ident = identifiability.Identifiability(ident.singular_values, ident.null_directions, differs)
    elif np.any(at_bound):
        status = IdStatus.AT_BOUND
    elif not best.converged:
        status = IdStatus.MAX_ITERATIONS
    else:
        status = IdStatus.CONVERGED
    # A coordinate at a bound gets no standard error; the others' are conditional on it
    # (the information of the free coordinates alone). SE(P) = dP/ds SE(s).
    if status is IdStatus.UNIDENTIFIABLE:
        std = scaling.derivative(p) * log_std_errors(jac, var, ~at_bound & ~ident.involved)
        std = np.where(ident.involved, np.inf, std)
    else:
        std = scaling.derivative(p) * log_std_errors(jac, var, ~at_bound)
    scale = 1.0 / sigma2 if sigma2 is not None else 1.0
    n_obs = prob.n_obs
    return Identification(
        params=p,
        std_errors=std,
        x0=theta[k:].reshape(ntr, n_states) if options.estimate_x0 else None,
        cost=float(best.cost * scale),
        rms_residual=float(math.sqrt(ss / n_obs)),
        iterations=best.iterations,
        starts=len(fits),
        status=status,
        rms_threshold=float(math.sqrt(poor_ss / n_obs)),
        start_costs=np.array([f.start_cost * scale for f in fits]),
        end_costs=np.array([f.cost * scale for f in fits]),
        names=names,
        singular_values=ident.singular_values,
        detail=detail,
    )


__all__ = ["identify"]
