"""A sweep: a base config, axes over any config key, repetitions; expanded into runs.

A sweep spec is a TOML file (or the same nested data)::

    name = "robustness-map"
    base = "paper-case1"        # a preset name, or a config TOML (relative to this file)
    repetitions = 1             # runs per grid point
    seed = 0                    # seeds the random axes
    max_runs = 1_000_000        # refuse a bigger sweep (raise it on purpose)

    [set]                       # fixed overrides of the base, dotted keys
    "trial.iterations" = 5

    [[axis]]                    # grid axes: their Cartesian product gives the points
    key = "controller.zeta0"
    logspace = [0.01, 10.0, 7]  # endpoints (values, not exponents) and count
    [[axis]]
    key = "controller.mode"
    values = ["ailc", "ilc"]    # or linspace = [lo, hi, count]

    [[axis]]                    # random axes: one draw per run (Monte Carlo)
    key = "plant.zeta"
    uniform = [0.05, 0.5]       # or loguniform = [lo, hi]

Conventions (which run is which):

- Points are the grid in row-major order over the axes as listed (the last axis varies
  fastest); ``run = point * repetitions + rep``.
- A run's noise seed is ``trial.seed`` of the base plus ``rep`` (unless ``trial.seed`` is
  itself an axis or set): every point sees the same noise realisations (common random
  numbers), and repetition 0 of a point is exactly ``ailc-mj run`` of its config.
- Random axes of run (point, rep) are drawn in the order listed from
  ``numpy.random.default_rng([seed, point, rep])``: reproducible, independent of how the
  runs are scheduled.

Size: the number of runs, ``points * repetitions``, is computed from the axes' counts before
anything is expanded and must not exceed ``max_runs`` (default :data:`MAX_RUNS`): a typo such
as ``linspace = [0, 1, 1e12]`` is refused at once instead of filling the memory.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ..config import ConfigError, ExperimentConfig, load_toml, preset_config, read_toml, with_overrides

if TYPE_CHECKING:
    import numpy as np

GRID_KINDS = ("values", "linspace", "logspace")
MAX_RUNS = 1_000_000
RANDOM_KINDS = ("uniform", "loguniform")

Value = float | int | str | bool
Row = dict[str, Any]  # a row of the runs or trials table: column name -> plain value


class SweepSpecError(ConfigError):
    """A sweep spec is not acceptable."""


@dataclass(frozen=True)
class Axis:
    """One swept config key.

    Attributes:
      key: dotted config key, e.g. ``"controller.zeta0"``.
      kind: "values", "linspace", "logspace" (grid) or "uniform", "loguniform" (random).
      args: the values (grid "values"), or ``(lo, hi, count)`` / ``(lo, hi)``.
    """

    key: str
    kind: str
    args: tuple[Value, ...]

    def __post_init__(self) -> None:
        where = f"axis {self.key!r}"
        if not isinstance(self.key, str) or not self.key:
            raise SweepSpecError(
                f"an axis key must be a dotted config key such as 'controller.zeta0', got {self.key!r}"
            )
        if self.kind not in GRID_KINDS + RANDOM_KINDS:
            raise SweepSpecError(f"{where}: kind must be one of {list(GRID_KINDS + RANDOM_KINDS)}, got {self.kind!r}")
        if self.kind == "values":
            if not self.args:
                raise SweepSpecError(f"{where}: values must be a non-empty list, got []")
            return
        if not all(isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) for v in self.args):
            raise SweepSpecError(f"{where}: {self.kind} needs numbers, got {list(self.args)}")
        nums = [float(v) for v in self.args]  # checked above: numbers (float() keeps ints' values)
        if self.kind in ("linspace", "logspace"):
            if len(nums) != 3 or nums[2] != int(nums[2]) or nums[2] < 1:
                raise SweepSpecError(
                    f"{where}: {self.kind} must be [lo, hi, count] with a whole count >= 1, got {list(self.args)}"
                )
        elif len(nums) != 2 or not nums[0] < nums[1]:
            raise SweepSpecError(f"{where}: {self.kind} must be [lo, hi] with lo < hi, got {list(self.args)}")
        if self.kind in ("logspace", "loguniform") and not (nums[0] > 0 and nums[1] > 0):
            raise SweepSpecError(f"{where}: {self.kind} needs positive endpoints, got {list(self.args[:2])}")

    @property
    def random(self) -> bool:
        return self.kind in RANDOM_KINDS

    @property
    def count(self) -> int:
        """How many grid values the axis has, without making them (1 for a random axis)."""
        if self.kind == "values":
            return len(self.args)
        if self.random:
            return 1
        return int(self.args[2])

    def grid(self) -> list[Value]:
        """The grid values (grid axes only)."""
        if self.kind == "values":
            return list(self.args)
        import numpy as np  # here, not above: a spec's structure and size are checked without it

        lo, hi, n = float(self.args[0]), float(self.args[1]), int(self.args[2])
        pts = np.linspace(lo, hi, n) if self.kind == "linspace" else np.geomspace(lo, hi, n)
        return [float(v) for v in pts]

    def draw(self, rng: np.random.Generator) -> float:
        """One random draw (random axes only)."""
        lo, hi = float(self.args[0]), float(self.args[1])
        if self.kind == "uniform":
            return float(rng.uniform(lo, hi))
        return float(math.exp(rng.uniform(math.log(lo), math.log(hi))))


@dataclass(frozen=True)
class RunSpec:
    """One run of a sweep: its indices and the overrides that make its config."""

    run: int
    point: int
    rep: int
    values: tuple[tuple[str, Value], ...]

    def row(self) -> dict[str, Value]:
        """The identifying columns of the run's row in the results table."""
        return {"run": self.run, "point": self.point, "rep": self.rep, **dict(self.values)}


@dataclass(frozen=True)
class SweepSpec:
    """A validated sweep (see the module docstring for the file format).

    Attributes:
      name: the sweep's name.
      base: a preset name or a config TOML path.
      axes: grid and random axes.
      repetitions: runs per grid point (>= 1).
      seed: seed of the random axes (>= 0).
      fixed: overrides applied to the base before the axes, dotted keys.
      base_dir: where a relative ``base`` path is looked up (the spec file's folder).
      max_runs: the largest number of runs accepted (:data:`MAX_RUNS`).
    """

    name: str
    base: str
    axes: tuple[Axis, ...] = ()
    repetitions: int = 1
    seed: int = 0
    fixed: tuple[tuple[str, Value], ...] = ()
    base_dir: str | None = None
    max_runs: int = MAX_RUNS
    _base_config: ExperimentConfig = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name.strip():
            raise SweepSpecError(f"name must be a non-empty string, got {self.name!r}")
        if not isinstance(self.base, str) or not self.base:
            raise SweepSpecError(f"base must be a preset name or a config TOML path (a string), got {self.base!r}")
        if self.base_dir is not None and not isinstance(self.base_dir, str):
            raise SweepSpecError(f"base_dir must be a directory path (a string), got {self.base_dir!r}")
        for key in ("repetitions", "max_runs"):
            value = getattr(self, key)
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise SweepSpecError(f"{key} must be an integer >= 1, got {value!r}")
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or self.seed < 0:
            raise SweepSpecError(f"seed must be a non-negative integer, got {self.seed!r}")
        for key, _ in self.fixed:
            if not isinstance(key, str):
                raise SweepSpecError(f"[set] keys must be dotted config keys, got {key!r}")
        # The size from the counts alone (exact integers), before any axis is expanded.
        if self.runs > self.max_runs:
            counts = " x ".join(f"{a.count} ({a.key})" for a in self.grid_axes) or "1"
            raise SweepSpecError(
                f"the sweep has {self.runs:.3g} runs, {counts} points x {self.repetitions} repetitions, above "
                f"max_runs = {self.max_runs}; shrink the axes or repetitions, or set max_runs in the spec"
            )
        keys = [a.key for a in self.axes] + [k for k, _ in self.fixed]
        dup = sorted({k for k in keys if keys.count(k) > 1})
        if dup:
            raise SweepSpecError(f"each key may be swept or set once; repeated: {dup}")
        object.__setattr__(self, "_base_config", self._load_base())
        # Validate every axis value against the config now, not in a worker later.
        for a in self.axes:
            samples = a.grid() if not a.random else [float(a.args[0]), float(a.args[1])]
            for v in samples:
                with_overrides(self.base_config, {a.key: v})

    def _load_base(self) -> ExperimentConfig:
        p = Path(self.base)
        if p.suffix == ".toml":
            if not p.is_absolute() and self.base_dir is not None:
                p = Path(self.base_dir) / p
            base = load_toml(p)
        else:
            base = preset_config(self.base)
        return with_overrides(base, dict(self.fixed)) if self.fixed else base

    @property
    def base_config(self) -> ExperimentConfig:
        """The base config with the fixed overrides applied."""
        return self._base_config

    @property
    def grid_axes(self) -> tuple[Axis, ...]:
        return tuple(a for a in self.axes if not a.random)

    @property
    def random_axes(self) -> tuple[Axis, ...]:
        return tuple(a for a in self.axes if a.random)

    @property
    def points(self) -> int:
        return math.prod(a.count for a in self.grid_axes)

    @property
    def runs(self) -> int:
        return self.points * self.repetitions

    def expand(self) -> list[RunSpec]:
        """Every run, in run order."""
        import numpy as np

        grid_axes, random_axes = self.grid_axes, self.random_axes
        grid = itertools.product(*(a.grid() for a in grid_axes))
        seeded = "trial.seed" in [a.key for a in self.axes] + [k for k, _ in self.fixed]
        base_seed = self.base_config.trial.seed
        out = []
        for point, values in enumerate(grid):
            for rep in range(self.repetitions):
                vals: list[tuple[str, Value]] = [(a.key, v) for a, v in zip(grid_axes, values, strict=True)]
                if random_axes:  # a generator costs ~25 us: none when nothing is drawn
                    rng = np.random.default_rng([self.seed, point, rep])
                    vals += [(a.key, a.draw(rng)) for a in random_axes]
                if not seeded:
                    vals.append(("trial.seed", base_seed + rep))
                out.append(RunSpec(run=point * self.repetitions + rep, point=point, rep=rep, values=tuple(vals)))
        return out

    def config(self, run: RunSpec) -> ExperimentConfig:
        """The experiment config of ``run``."""
        return with_overrides(self.base_config, dict(run.values))

    def to_dict(self) -> dict[str, Any]:
        """Plain data, the spec file's layout (``from_dict(spec.to_dict())`` rebuilds it)."""
        return {
            "name": self.name,
            "base": self.base,
            "repetitions": self.repetitions,
            "seed": self.seed,
            "set": dict(self.fixed),
            "axis": [{"key": a.key, a.kind: list(a.args)} for a in self.axes],
            "base_dir": self.base_dir,
            # only when raised: the manifests of sweeps written before the key stay equal
            **({"max_runs": self.max_runs} if self.max_runs != MAX_RUNS else {}),
        }


def from_dict(data: dict[str, Any], *, name: str = "sweep", base_dir: str | None = None) -> SweepSpec:
    """Build a :class:`SweepSpec` from nested plain data (the TOML layout)."""
    if not isinstance(data, dict):
        raise SweepSpecError(f"a sweep spec must be a table of keys, got {type(data).__name__} {data!r:.60}")
    known = {"name", "base", "repetitions", "seed", "set", "axis", "base_dir", "max_runs"}
    for key in data:
        if key not in known:
            raise SweepSpecError(f"unknown sweep key {key!r} (known: {', '.join(sorted(known))})")
    if "base" not in data:
        raise SweepSpecError("the sweep spec needs base = a preset name or a config TOML")
    entries = data.get("axis", [])
    if not isinstance(entries, list):
        raise SweepSpecError(f"axis must be a list of [[axis]] tables, got {entries!r:.60}")
    axes = []
    for j, entry in enumerate(entries):
        if not isinstance(entry, dict) or "key" not in entry:
            raise SweepSpecError(f"axis {j} must be a table with key = 'section.name', got {entry!r}")
        kinds = [k for k in entry if k != "key"]
        if len(kinds) != 1 or kinds[0] not in GRID_KINDS + RANDOM_KINDS:
            raise SweepSpecError(
                f"axis {entry['key']!r} must have exactly one of {list(GRID_KINDS + RANDOM_KINDS)}, got {kinds}"
            )
        args = entry[kinds[0]]
        if not isinstance(args, list):
            raise SweepSpecError(f"axis {entry['key']!r}: {kinds[0]} must be a list, got {args!r}")
        axes.append(Axis(key=entry["key"], kind=kinds[0], args=tuple(args)))
    fixed = data.get("set", {})
    if not isinstance(fixed, dict):
        raise SweepSpecError(f"[set] must be a table of dotted keys, got {fixed!r}")
    return SweepSpec(
        name=data.get("name", name),
        base=data["base"],
        axes=tuple(axes),
        repetitions=data.get("repetitions", 1),
        seed=data.get("seed", 0),
        fixed=tuple(fixed.items()),
        base_dir=data.get("base_dir", base_dir),
        max_runs=data.get("max_runs", MAX_RUNS),
    )


def load_spec(path: str | Path) -> SweepSpec:
    """Read a sweep spec TOML file."""
    path = Path(path)
    data = read_toml(path, "sweep spec", SweepSpecError)
    return from_dict(data, name=path.stem, base_dir=str(path.parent.resolve()))


__all__ = ["MAX_RUNS", "Axis", "RunSpec", "SweepSpec", "SweepSpecError", "from_dict", "load_spec"]
