"""The field checks of a config: type before range, and errors that name the key, the expected
and the received. Numpy-free (the command line checks a config before numpy loads)."""

from __future__ import annotations

import dataclasses
import math
import sys
import typing
from typing import Any

from .. import _choices


class ConfigError(ValueError):
    """A configuration value, key or file is not acceptable."""


def positive(name: str, value: Any, *, allow_none: bool = False) -> None:
    if value is None and allow_none:
        return
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) or value <= 0:
        raise ConfigError(f"{name} must be a positive number, got {value!r}")


def pair(name: str, value: Any) -> tuple[float, float]:
    try:
        lo, hi = (float(v) for v in value)
    except (TypeError, ValueError):
        raise ConfigError(f"{name} must be a pair [lo, hi] of numbers, got {value!r}") from None
    return lo, hi


def choice(name: str, value: Any, choices: tuple[str, ...]) -> None:
    if not isinstance(value, str) or value not in choices:
        raise ConfigError(f"{name} must be one of {list(choices)}, got {value!r}")


def is_number(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


# What each annotation of a config field accepts, and how an error message says so.
_KINDS: dict[str, tuple[str, Any]] = {
    "float": ("a number", is_number),
    "int": ("an integer", lambda v: isinstance(v, int) and not isinstance(v, bool)),
    "str": ("a string", lambda v: isinstance(v, str)),
    "bool": ("true or false", lambda v: isinstance(v, bool)),
    "tuple[str, ...]": (
        "a list of strings",
        lambda v: isinstance(v, (list, tuple)) and len(v) >= 1 and all(isinstance(x, str) for x in v),
    ),
    "tuple[float, ...]": (
        "a list of numbers",
        lambda v: isinstance(v, (list, tuple)) and len(v) >= 1 and all(is_number(x) for x in v),
    ),
    "tuple[float, float]": (
        "a pair [a, b] of numbers",
        lambda v: isinstance(v, (list, tuple)) and len(v) == 2 and all(is_number(x) for x in v),
    ),
}


def finite(value: Any) -> bool:
    if isinstance(value, (list, tuple)):
        return all(finite(v) for v in value)
    return not isinstance(value, float) or math.isfinite(value)


# the Literal types of ailc_mj._choices, by the name an annotation uses (their values are strings)
_LITERALS = {name for name in _choices.__all__ if typing.get_origin(getattr(_choices, name)) is typing.Literal}


_FieldKinds = tuple[tuple[str, bool, tuple[tuple[str, Any], ...]], ...]
_FIELD_KINDS: dict[type, _FieldKinds] = {}


def _field_kinds(cls: type) -> _FieldKinds:
    """Per field of the dataclass ``cls``: (name, None allowed, the ``_KINDS`` its annotation
    names); parsed once per class (a sweep builds and checks thousands of configs)."""
    if cls not in _FIELD_KINDS:
        out = []
        for f in dataclasses.fields(cls):
            kinds = ["str" if k.strip() in _LITERALS else k.strip() for k in str(f.type).split("|")]
            out.append((f.name, "None" in kinds, tuple(_KINDS[k] for k in kinds if k in _KINDS)))
        _FIELD_KINDS[cls] = tuple(out)
    return _FIELD_KINDS[cls]


def check_types(section: str, obj: Any) -> None:
    """Check every field of the dataclass ``obj`` against its annotation (see ``_KINDS``).

    Numbers must also be finite: no key of a config has a meaning for NaN or infinity.
    """
    for name, optional, known in _field_kinds(type(obj)):
        value = getattr(obj, name)
        if (value is None and optional) or not known:
            continue
        if not any(accepts(value) for _, accepts in known):
            expected = " or ".join(what for what, _ in known) + (" (or left out)" if optional else "")
            raise ConfigError(f"{section}.{name} must be {expected}, got {value!r}")
        if not finite(value):
            raise ConfigError(f"{section}.{name} must be finite, got {value!r}")


def check_noise(key: str, value: float | None) -> None:
    """A noise standard deviation (m) is None, 0, or one whose variance is a normal float64:
    the identification weights by ``1 / noise_std**2``."""
    if value is None or value == 0:
        return
    if not (is_number(value) and value > 0 and sys.float_info.min < value * value < math.inf):
        raise ConfigError(f"{key} must be 0 or between 1.5e-154 and 1.3e154 m (its square is a weight), got {value!r}")


def limit(key: str, what: str, need: float, limit: int, fix: str) -> None:
    """Refuse ``need`` (a count, possibly astronomically large or inf) above ``limit``."""
    if not need <= limit:
        raise ConfigError(f"{what} = {need:.3g} is above the limit {key} = {limit}; {fix} (or raise {key})")


def check_name(name: Any) -> None:
    """A run's name becomes a directory under ``runs/``: one plain path component."""
    if (
        not isinstance(name, str)
        or not name.strip()
        or name in (".", "..")
        or any(c in name for c in ("/", "\\", "\0"))
    ):
        raise ConfigError(
            f"name must be a plain directory name (no '/' or '\\', not '..'; it becomes runs/NAME), got {name!r}"
        )


def did_you_mean(key: str, options: list[str]) -> str:
    import difflib  # here: only an error needs it

    close = difflib.get_close_matches(key, options, n=1)
    return f" (did you mean {close[0]!r}?)" if close else f" (known: {', '.join(options)})"


__all__ = [
    "ConfigError",
    "check_name",
    "check_noise",
    "check_types",
    "choice",
    "did_you_mean",
    "is_number",
    "limit",
    "pair",
    "positive",
]
