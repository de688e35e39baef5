"""Output-error identification of the model's parameters from measured trials, pure math.

- :mod:`~ailc_mj.identification.output_error`: :func:`identify`, the global search within bounds;
- :mod:`~ailc_mj.identification.data`: its inputs and result; :mod:`~ailc_mj.identification.status`:
  the outcome with its message;
- :mod:`~ailc_mj.identification.problem` (residuals, Jacobian), :mod:`~ailc_mj.identification.search`
  (Levenberg-Marquardt), :mod:`~ailc_mj.identification.initial` (equation-error starts);
- :mod:`~ailc_mj.identification.scaling` (the search coordinates: log or linear per parameter),
  :mod:`~ailc_mj.identification.multistart` (the refinements so far, the stopping rule, the
  global stage), :mod:`~ailc_mj.identification.design` (the grid's replacement for p != 2: a
  Halton design and its local minima), :mod:`~ailc_mj.identification.identifiability` (the
  rank of the information matrix: the directions the data cannot determine).
"""

from typing import TYPE_CHECKING

from .._lazy import lazy

if TYPE_CHECKING:
    from .data import Identification as Identification
    from .data import IdentificationOptions as IdentificationOptions
    from .data import TrialData as TrialData
    from .initial import arx_initial_estimate as arx_initial_estimate
    from .initial import integral_initial_estimate as integral_initial_estimate
    from .output_error import identify as identify
    from .status import IdStatus as IdStatus

# Loaded on first use (PEP 562): `loop.status` needs IdStatus, not the search (scipy.special).
_WHERE = {
    "Identification": "data",
    "IdentificationOptions": "data",
    "TrialData": "data",
    "arx_initial_estimate": "initial",
    "integral_initial_estimate": "initial",
    "identify": "output_error",
    "IdStatus": "status",
}
__getattr__, __dir__ = lazy(__name__, _WHERE, globals())

__all__ = [
    "IdStatus",
    "Identification",
    "IdentificationOptions",
    "TrialData",
    "arx_initial_estimate",
    "identify",
    "integral_initial_estimate",
]
