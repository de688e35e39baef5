"""The comparison the fixtures fall back to on other numerics (``tests/numerics.py``): it
accepts what other arithmetic did to the same code, and still catches a changed result."""

from __future__ import annotations

import copy
import gzip
import json

import pytest

import numerics
from behaviour import FIXTURES as BEHAVIOUR
from behaviour import NAMES, NOT_ACROSS_NUMERICS

OTHER = numerics.FIXTURES / "other_numerics"
BEHAVIOUR_NAMES = (*NAMES, "old_run", "old_sweep")


def _other(name: str):
    return json.loads(gzip.decompress((OTHER / f"{name}.json.gz").read_bytes()))


@pytest.mark.parametrize("name", BEHAVIOUR_NAMES)
def test_the_earlier_machines_fixtures_are_the_same_results_within_the_tolerance(name: str) -> None:
    """Written by the same code on another CPU (sessions 1-4), differing in the last bits."""
    want, got = _other(name), json.loads((BEHAVIOUR / f"{name}.json").read_text())
    assert want != got  # they do differ (else this tests nothing)
    assert numerics.differences(want, got, skip=NOT_ACROSS_NUMERICS) == []


def test_the_earlier_machines_sweep_task_tables_are_the_same_within_the_tolerance() -> None:
    want = _other("sweep_tiny_before")
    got = json.loads((numerics.FIXTURES / "sweep_tiny_before.json").read_text())
    for table in ("runs", "trials"):
        assert numerics.differences(numerics.rows(want[table]), numerics.rows(got[table])) == []


def _laws() -> dict:
    return json.loads((BEHAVIOUR / "sweep_laws.json").read_text())


def test_a_changed_status_count_or_float_is_a_difference() -> None:
    base = _laws()
    row = base["runs"][3]
    assert isinstance(row["rms_final"], float) and row["rms_final"] > 1e-3
    for key, value in (
        ("status", "diverged"),
        ("trials", row["trials"] + 1),
        ("rms_final", row["rms_final"] * (1 + 1e-4)),
    ):
        changed = copy.deepcopy(base)
        changed["runs"][3][key] = value
        found = numerics.differences(base, changed)
        assert len(found) == 1 and f"runs[3].{key}" in found[0], (key, found)
    moved = copy.deepcopy(base)
    moved["runs"][3]["rms_final"] = row["rms_final"] * (1 + 1e-7)  # last bits of other arithmetic
    assert numerics.differences(base, moved) == []


def test_a_missing_row_or_column_is_a_difference() -> None:
    base = _laws()
    fewer = copy.deepcopy(base)
    fewer["trials"].pop()
    assert numerics.differences(base, fewer) == [f".trials: length {len(base['trials'])} != {len(fewer['trials'])}"]
    renamed = copy.deepcopy(base)
    renamed["runs"][0]["rms_last"] = renamed["runs"][0].pop("rms_final")
    assert ".runs[0]: keys" in numerics.differences(base, renamed)[0]


def test_an_arrays_hash_is_compared_by_dtype_and_shape_and_a_printed_number_by_its_digits() -> None:
    h = "<f8[3, 4]:" + "0" * 64
    assert numerics.differences({"a": h}, {"a": "<f8[3, 4]:" + "1" * 64}) == []
    assert numerics.differences({"a": h}, {"a": "<f8[3, 5]:" + "0" * 64}) != []
    assert numerics.differences(["0.99"], ["0.98"]) == []  # one unit of the last printed digit
    assert numerics.differences(["0.99"], ["0.97"]) != []
    assert numerics.differences(["3.7e-12"], ["9.8e-13"]) == []  # rounding-level, below ATOL
    assert numerics.differences(["nan"], ["0.5"]) != []


def test_a_z_score_is_compared_only_where_its_error_is_above_the_rounding_level() -> None:
    rounding = {"id_error": 4e-12, "id_z": 19.0}
    assert numerics.differences(rounding, {"id_error": 3e-12, "id_z": 7.0}) == []
    real = {"id_error": 1.5e-6, "id_z": 0.66}
    assert numerics.differences(real, {"id_error": 1.5e-6, "id_z": 0.70}) != []


def test_the_fingerprint_names_what_differs() -> None:
    ref = numerics.fingerprint()
    assert set(ref) == set(numerics.reference())  # the committed one has the same fields
    assert isinstance(ref["blas"], list) and ref["blas"]
