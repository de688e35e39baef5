"""From a config to a run: :func:`build` makes the :class:`Experiment` (plant, problem, law, options).

- :mod:`~ailc_mj.experiment.build`: :class:`Experiment` and :func:`build`;
- :mod:`~ailc_mj.experiment.plant`: the plant of a config and its truth;
- :mod:`~ailc_mj.experiment.laws`: the law (the registry's, behind the Q-filter);
- :mod:`~ailc_mj.experiment.inputs`: ``U_0`` from a ``.npy`` file.
"""

from importlib import import_module
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from .build import Experiment as Experiment
    from .build import build as build
    from .inputs import load_initial_input as load_initial_input
    from .laws import build_law as build_law
    from .plant import build_plant as build_plant
    from .plant import check_model as check_model

# Loaded on first use (PEP 562): a sweep's main process reads one rule of ``inputs`` while it
# builds tasks, and must not wait for the run machinery ``build`` imports (~0.6 s).
_WHERE = {
    "Experiment": "build",
    "build": "build",
    "load_initial_input": "inputs",
    "build_law": "laws",
    "build_plant": "plant",
    "check_model": "plant",
}


def __getattr__(name: str) -> Any:
    where = _WHERE.get(name)
    if where is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(import_module(f".{where}", __name__), name)
    globals()[name] = value
    return value


__all__ = ["Experiment", "build", "build_law", "build_plant", "check_model", "load_initial_input"]
