"""Where a fixture's bits hold: the numerical environment, and what "the same results" means
on another one.

The fixtures of "behaviour identical" (``behaviour.py``) and of the sweep tasks
(``fixtures/sweep_tiny_before.json``) hold the code's numbers bit for bit. Those bits are a
property of the code *and* of the arithmetic under it: numpy picks its loops for ``exp``,
``sin``, sums and products by the CPU's instruction sets (AVX2, AVX-512, ...), OpenBLAS picks
its kernels by the CPU (``Haswell``, ``SkylakeX``, ``Zen``), and a new numpy, scipy or MuJoCo
release may round differently. Measured (session 5): the same code on an AMD EPYC (AVX2,
OpenBLAS "Haswell") moved the last bits of the fixtures written on the earlier sessions'
machine, with every status, verdict, count and iteration equal; the code before issue 10's
move and before issue 12's task rework, run on the new machine, equal today's code there bit
for bit.

So each fixture set records :func:`fingerprint` of the machine it was written on
(``fixtures/numerics.json``). Where this machine's fingerprint is the same, the tests compare
exactly (a refactoring that changes no computation changes no bit). Elsewhere they compare
with :func:`differences`: everything but floats exactly (statuses, verdicts, counts, shapes),
floats within ``RTOL`` / ``ATOL``, and they say which comparison ran (a pytest warning).
``fixtures/other_numerics/`` keeps the earlier machine's fixtures, and
``test_numerics.py`` checks that the tolerance accepts them against this set and rejects a
real change.
"""

from __future__ import annotations

import json
import math
import platform
import re
from pathlib import Path
from typing import Any

FIXTURES = Path(__file__).resolve().parent / "fixtures"
REFERENCE = FIXTURES / "numerics.json"

# Measured between the two machines (fixtures/other_numerics against this set): floats moved by
# at most 5.5e-6 relative (id_z and id_error of noisy identifications: an estimate that moved
# by ~1e-8 relative of its value, against a truth it is ~1e-6 from) or by at most 3e-11
# absolute (errors and standard errors at the rounding level of a noise-free fit).
RTOL = 1e-5
ATOL = 1e-9
# A z-score of an error at the rounding level is a ratio of two rounding errors: not compared
# (with tolerance) where the row's id_error is below ATOL.
_ROUNDING_RATIOS = {"id_z": "id_error"}
# "f32[3, 4]:<sha256>": the dtype and shape are compared, the hash only exactly.
_HASH = re.compile(r"^([<>|][a-zA-Z]\d+\[[\d, ]*\]):[0-9a-f]{64}$")
_NUMBER = re.compile(r"^[-+]?(?:\d+\.\d*|\.\d+|\d+)(?:[eE][-+]?\d+)?$")


def fingerprint() -> dict[str, Any]:
    """What decides the bits of a result here: library versions, numpy's CPU features,
    the BLAS libraries' kernels, the C library and Python's version (``sum`` of floats is
    compensated from 3.12 on)."""
    import mujoco
    import numpy as np
    import scipy
    import scipy.linalg  # loads scipy's own OpenBLAS, for threadpoolctl to see
    from threadpoolctl import threadpool_info

    try:  # numpy 2
        from numpy._core._multiarray_umath import __cpu_features__  # type: ignore[attr-defined]
    except ImportError:  # numpy 1.26
        from numpy.core._multiarray_umath import __cpu_features__  # type: ignore[attr-defined,no-redef]

    blas = sorted(
        f"{i.get('internal_api')} {i.get('version')} {i.get('architecture')}"
        for i in threadpool_info()
        if i.get("user_api") == "blas"
    )
    return {
        "python": ".".join(platform.python_version_tuple()[:2]),
        "machine": platform.machine(),
        "libc": " ".join(platform.libc_ver()),
        "numpy": np.__version__,
        "scipy": scipy.__version__,
        "mujoco": mujoco.__version__,
        "blas": blas,
        "cpu_features": sorted(k for k, v in __cpu_features__.items() if v),
    }


def reference() -> dict[str, Any]:
    """The fingerprint the committed fixtures were written with."""
    return json.loads(REFERENCE.read_text())


def exact_here() -> bool:
    """Whether this machine computes the committed fixtures' bits (same fingerprint)."""
    return fingerprint() == reference()


def mismatch() -> str:
    """The fingerprint's fields that differ here, for messages."""
    here, ref = fingerprint(), reference()
    parts = []
    for k in sorted(k for k in set(here) | set(ref) if here.get(k) != ref.get(k)):
        a, b = ref.get(k), here.get(k)
        if isinstance(a, list) and isinstance(b, list):
            gone, new = sorted(set(a) - set(b)), sorted(set(b) - set(a))
            parts.append(f"{k}: " + " ".join([*(f"-{x}" for x in gone), *(f"+{x}" for x in new)]))
        else:
            parts.append(f"{k}: {a!r} -> {b!r}")
    return "; ".join(parts)


def rows(columns: dict[str, list]) -> list[dict]:
    """A table's columns (``to_pydict()``) as its rows (``to_pylist()``), for :func:`differences`."""
    return [dict(zip(columns, values, strict=True)) for values in zip(*columns.values(), strict=True)]


def assert_close_elsewhere(what: str, want: Any, got: Any, *, skip: tuple[str, ...] = ()) -> None:
    """The comparison off the fixtures' numerics: say so (a warning naming what differs in
    the fingerprint), and fail on any of :func:`differences`."""
    import warnings

    warnings.warn(
        f"{what}: compared within rtol {RTOL:g} / atol {ATOL:g}, not bit for bit "
        f"(the fixtures were written on other numerics: {mismatch()})",
        stacklevel=2,
    )
    found = differences(want, got, skip=skip)
    assert not found, f"{what} differs from its fixture beyond the tolerance:\n" + "\n".join(found)


def differences(want: Any, got: Any, *, skip: tuple[str, ...] = (), limit: int = 20) -> list[str]:
    """Where ``got`` is not the same result as ``want`` on other arithmetic (plain JSON data).

    Equal: dict keys, list lengths, every string, int, bool and None; an array's hash by its
    dtype and shape; a number printed in text within the tolerance or one unit of its last
    printed digit; floats within ``ATOL + RTOL * max(|a|, |b|)`` (NaN equals NaN). Keys named
    in ``skip`` are not compared. At most ``limit`` differences are listed.
    """
    out: list[str] = []
    _walk(want, got, "", skip, out)
    return out[:limit]


def _close(a: float, b: float, tol: float = 0.0) -> bool:
    if math.isnan(a) or math.isnan(b):
        return math.isnan(a) and math.isnan(b)
    if math.isinf(a) or math.isinf(b):
        return a == b
    return abs(a - b) <= max(tol, ATOL + RTOL * max(abs(a), abs(b)))


def _last_digit(text: str) -> float:
    """One unit of the last printed digit of a number as text ("0.0125" -> 1e-4, "3e-12" -> 1e-12)."""
    mantissa, _, exp = text.lower().partition("e")
    decimals = len(mantissa.partition(".")[2])
    return 10.0 ** (int(exp or 0) - decimals)


def _walk(a: Any, b: Any, where: str, skip: tuple[str, ...], out: list[str]) -> None:
    if isinstance(a, dict):
        if not isinstance(b, dict) or a.keys() != b.keys():
            out.append(f"{where}: keys {sorted(a)} != {sorted(b) if isinstance(b, dict) else b!r}")
            return
        for k in a:
            if k in skip:
                continue
            ratio_of = _ROUNDING_RATIOS.get(k)
            if ratio_of is not None and _rounding_level(a.get(ratio_of)) and _rounding_level(b.get(ratio_of)):
                continue
            _walk(a[k], b[k], f"{where}.{k}", skip, out)
    elif isinstance(a, list):
        if not isinstance(b, list) or len(a) != len(b):
            out.append(f"{where}: length {len(a)} != {len(b) if isinstance(b, list) else b!r}")
            return
        for i, (x, y) in enumerate(zip(a, b, strict=True)):
            _walk(x, y, f"{where}[{i}]", skip, out)
    elif isinstance(a, float) and isinstance(b, float | int) and not isinstance(b, bool):
        if not _close(a, float(b)):
            out.append(f"{where}: {b!r} != {a!r} (rel {abs(a - b) / max(abs(a), abs(b)):.1e})")
    elif isinstance(a, str) and isinstance(b, str):
        ha, hb = _HASH.match(a), _HASH.match(b)
        if ha and hb:
            if ha.group(1) != hb.group(1):
                out.append(f"{where}: array {hb.group(1)} != {ha.group(1)}")
        elif _NUMBER.match(a) and _NUMBER.match(b):
            # printed values of nearly equal numbers may straddle a rounding boundary: one unit
            if not _close(float(a), float(b), (1 + 1e-9) * max(_last_digit(a), _last_digit(b))):
                out.append(f"{where}: {b} != {a}")
        elif a != b:
            out.append(f"{where}: {b!r} != {a!r}")
    elif a != b:
        out.append(f"{where}: {b!r} != {a!r}")


def _rounding_level(x: Any) -> bool:
    return isinstance(x, float) and not math.isnan(x) and abs(x) <= ATOL
