"""Behaviour identical (issue 10): the command line writes the numbers it wrote before the
layout changed. The fixtures and what they hold: ``tests/behaviour.py``.

On the numerics the fixtures were written with (``tests/numerics.py``: same library
versions, CPU features and BLAS kernels) they are compared exactly, bit for bit (floats as
``repr``): no computation was to change, so no tolerance is due. On other numerics the bits
cannot hold; there everything but floats is compared exactly and floats within
``numerics.RTOL``/``ATOL``, and a warning says so."""

from __future__ import annotations

import difflib
import json

import pytest

import numerics
from behaviour import (
    FIXTURES,
    NAMES,
    NOT_ACROSS_NUMERICS,
    current,
    fixture_path,
    resume_old_run,
    resume_old_sweep,
)

pytestmark = pytest.mark.slow


def _assert_same(name: str, want: str, got: str) -> None:
    if numerics.exact_here():
        if got != want:
            lines = difflib.unified_diff(want.splitlines(True), got.splitlines(True), "fixture", "now")
            diff = "".join(list(lines)[:80])
            pytest.fail(f"{name} differs from its fixture (exact: the fixture's numerics are this machine's):\n{diff}")
        return
    numerics.assert_close_elsewhere(name, json.loads(want), json.loads(got), skip=NOT_ACROSS_NUMERICS)


@pytest.mark.slow
@pytest.mark.parametrize("name", NAMES)
def test_the_commands_write_the_numbers_of_the_fixture(name: str) -> None:
    _assert_same(name, fixture_path(name).read_text(), current(name))


@pytest.mark.slow
def test_a_run_written_before_the_move_resumes_to_its_uninterrupted_result(tmp_path) -> None:
    _assert_same("old_run", (FIXTURES / "old_run.json").read_text(), resume_old_run(tmp_path))


@pytest.mark.slow
def test_a_sweep_written_before_the_move_resumes_to_its_uninterrupted_tables(tmp_path) -> None:
    _assert_same("old_sweep", (FIXTURES / "old_sweep.json").read_text(), resume_old_sweep(tmp_path))
