"""The all-pole recursion ``b(q) y = w`` that the SISO inverse runs: scipy's compiled filter,
without importing ``scipy.signal``.

``scipy.signal.lfilter([1], b, w)`` is one call into the compiled ``_sigtools._linear_filter``
(direct form II transposed, coefficients normalized by ``b[0]`` inside it). Importing
``scipy.signal`` to reach it costs 0.45-0.55 s on an idle machine (the package imports
scipy.stats, scipy.interpolate, scipy.optimize, scipy.spatial and scipy.ndimage), which every
``ailc-mj run`` of the slider and every sweep worker paid before its first learning update:
about 40 % of a worker's start-up. The extension module itself loads in ~0.07 s, so it is
loaded from scipy.signal's directory without running that package's ``__init__``, and called
with exactly the arguments ``lfilter`` passes it, so the result is the same bit for bit
(tests/test_recursion.py compares the two on stable filters of orders 1 to 4).

If a scipy release moves or changes the extension (it is private), :func:`all_pole` falls back
to ``scipy.signal.lfilter`` itself: slower to start, never different.
"""

from __future__ import annotations

import importlib.machinery
import importlib.util
from collections.abc import Callable
from functools import cache
from typing import Any

import numpy as np

from .._types import Array


@cache
def _linear_filter() -> Callable[..., Any] | None:
    """scipy.signal's ``_sigtools._linear_filter``, loaded alone; None if that is not possible."""
    try:
        pkg = importlib.util.find_spec("scipy.signal")  # locates the package, does not import it
        where = None if pkg is None else pkg.submodule_search_locations
        spec = None if where is None else importlib.machinery.PathFinder.find_spec("_sigtools", list(where))
        if spec is None or spec.loader is None:
            return None
        spec.name = "scipy.signal._sigtools"  # its own name: the module's init looks it up
        module = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(module)
        fn = getattr(module, "_linear_filter", None)
        return fn if callable(fn) else None
    except Exception:  # any failure means: use the public function instead
        return None


def all_pole(b: Array, w: Array) -> Array:
    """``y`` with ``sum_k b[k] y[i-k] = w[i]`` from rest (``b[0] != 0``): ``lfilter([1], b, w)``."""
    fn = _linear_filter()
    if fn is not None:
        try:
            # a fresh numerator each call, as lfilter's atleast_1d makes one
            return np.asarray(fn(np.ones(1), np.asarray(b, dtype=np.float64), np.asarray(w, dtype=np.float64), -1))
        except (TypeError, AttributeError):  # an incompatible private signature: the public path
            pass
    import scipy.signal

    return np.asarray(scipy.signal.lfilter([1.0], b, w), dtype=np.float64)


__all__ = ["all_pole"]
