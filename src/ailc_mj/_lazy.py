"""A package's names loaded on first use (PEP 562):
``__getattr__, __dir__ = lazy(__name__, WHERE, globals())``.

``WHERE`` maps each public name to the submodule that defines it. The first access imports
that submodule and keeps the value in the package's namespace, so later accesses are plain
lookups; ``dir()`` (and so tab completion) lists the names before they are loaded. Used where
a light part of a package is needed before its heavy parts (a sweep's main process needs
enums and the atomic write, not the run machinery behind them).
"""

from __future__ import annotations

from collections.abc import Callable
from importlib import import_module
from typing import Any


def lazy(
    package: str, where: dict[str, str], namespace: dict[str, Any]
) -> tuple[Callable[[str], Any], Callable[[], list[str]]]:
    """The ``__getattr__`` and ``__dir__`` of ``package``: ``name`` from ``package.where[name]``."""

    def __getattr__(name: str) -> Any:
        module = where.get(name)
        if module is None:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        value = getattr(import_module(f".{module}", package), name)
        namespace[name] = value
        return value

    def __dir__() -> list[str]:
        return sorted(set(namespace) | set(where))

    return __getattr__, __dir__


__all__ = ["lazy"]
