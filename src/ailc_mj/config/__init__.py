"""One validated, frozen configuration per experiment; presets; TOML files; the law registry.

A config has three sections, mirrored one-to-one in TOML (:mod:`~ailc_mj.config.schema`)::

    [plant]        the real plant: MJCF file and overrides of its truth
    [controller]   what the controller knows and does
    [trial]        the time grid, the reference and the run
    [[unknowns]]   the MJCF attributes identified (parameterization "mjcf", :mod:`~ailc_mj.config.unknowns`)

Change a config with :func:`dataclasses.replace` (or :func:`with_overrides` for dotted keys);
every constructor validates (:mod:`~ailc_mj.config.validate`). Presets
(:mod:`~ailc_mj.config.presets`), TOML and plain data (:mod:`~ailc_mj.config.toml`), file
look-up (:mod:`~ailc_mj.config.paths`), the laws a config can name
(:mod:`~ailc_mj.config.laws`). Nothing here imports numpy.
"""

from .laws import LAW_NAMES as LAW_NAMES
from .laws import LAWS as LAWS
from .paths import initial_input_path as initial_input_path
from .paths import resolve_model_path as resolve_model_path
from .presets import PRESETS as PRESETS
from .presets import preset_config as preset_config
from .schema import DEFAULT_MODEL as DEFAULT_MODEL
from .schema import SECTIONS as SECTIONS
from .schema import ControllerConfig as ControllerConfig
from .schema import ExperimentConfig as ExperimentConfig
from .schema import PlantConfig as PlantConfig
from .schema import TrialConfig as TrialConfig
from .schema import check_steps as check_steps
from .toml import from_dict as from_dict
from .toml import load_toml as load_toml
from .toml import read_toml as read_toml
from .toml import with_overrides as with_overrides
from .unknowns import ATTRIBUTES as ATTRIBUTES
from .unknowns import UnknownConfig as UnknownConfig
from .validate import ConfigError as ConfigError
from .validate import check_noise as check_noise

__all__ = [
    "ATTRIBUTES",
    "DEFAULT_MODEL",
    "LAWS",
    "LAW_NAMES",
    "PRESETS",
    "SECTIONS",
    "ConfigError",
    "ControllerConfig",
    "ExperimentConfig",
    "PlantConfig",
    "TrialConfig",
    "UnknownConfig",
    "check_noise",
    "check_steps",
    "from_dict",
    "initial_input_path",
    "load_toml",
    "preset_config",
    "read_toml",
    "resolve_model_path",
    "with_overrides",
]
