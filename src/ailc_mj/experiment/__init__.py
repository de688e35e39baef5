"""From a config to a run: :func:`build` makes the :class:`Experiment` (plant, problem, law, options).

- :mod:`~ailc_mj.experiment.build`: :class:`Experiment` and :func:`build`;
- :mod:`~ailc_mj.experiment.plant`: the plant of a config and its truth;
- :mod:`~ailc_mj.experiment.laws`: the law (the registry's, behind the Q-filter);
- :mod:`~ailc_mj.experiment.inputs`: ``U_0`` from a ``.npy`` file.
"""

from .build import Experiment as Experiment
from .build import build as build
from .inputs import load_initial_input as load_initial_input
from .laws import build_law as build_law
from .plant import build_plant as build_plant
from .plant import check_model as check_model

__all__ = ["Experiment", "build", "build_law", "build_plant", "check_model", "load_initial_input"]
