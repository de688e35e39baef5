"""A run that keeps only its last trial's arrays (``keep="last"``, what ``ailc-mj run`` does):
the same results as one that keeps them all, bit for bit, in memory and on disk; the arrays
of older trials are released, and asking for them says where they are.

Every comparison is exact (no tolerance): the option changes what is kept, not what is
computed.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from ailc_mj.cli import main
from ailc_mj.config import from_dict
from ailc_mj.experiment import build
from ailc_mj.io.atomic import write_npz, write_npz_lazy
from ailc_mj.loop import RunStepper
from ailc_mj.loop.records import RELEASED, TRIAL_ARRAYS

# the slider on the MuJoCo plant, short: 4 learning updates of N = 200, sensor noise on
CONFIG = {
    "name": "keep",
    "trial": {"duration": 2.0, "iterations": 4, "tolerance": 0.0, "seed": 3},
    "plant": {"kind": "mujoco", "noise_std": 1e-4},
}


def _runs(config: dict) -> tuple:
    exp = build(from_dict(config))
    return exp.run(), exp.run(keep="last")


def _assert_same_results(full, last) -> None:
    assert (last.status, last.message, last.best_k) == (full.status, full.message, full.best_k)
    np.testing.assert_array_equal(last.best_input, full.best_input)
    assert [_row(r) for r in last.records] == [_row(r) for r in full.records]
    for a, b in zip(last.records, full.records, strict=True):
        np.testing.assert_array_equal(a.estimate, b.estimate)
        np.testing.assert_array_equal(a.std_errors, b.std_errors)


def _row(rec) -> dict:
    """The record's summary row without its wall times, floats by repr (NaN equals NaN)."""
    drop = ("trial_seconds", "controller_seconds")
    return {k: repr(v) for k, v in rec.metrics().items() if k not in drop}


def test_keep_last_gives_the_same_run_and_releases_the_older_trials() -> None:
    full, last = _runs(CONFIG)
    assert len(full.records) == 5
    _assert_same_results(full, last)
    assert all(r.kept for r in full.records)
    assert [r.kept for r in last.records] == [False, False, False, False, True]
    for r in last.records[:-1]:
        assert all(getattr(r, f) is RELEASED for f in TRIAL_ARRAYS)
    for f in TRIAL_ARRAYS:
        a, b = getattr(last.records[-1], f), getattr(full.records[-1], f)
        assert (a is None) == (b is None)
        if a is not None:
            np.testing.assert_array_equal(a, b)
    np.testing.assert_array_equal(last.rms, full.rms)
    with pytest.raises(ValueError, match=r'trials 0\.\.3 were released .*keep="last"'):
        last.stack("y")


def test_keep_last_keeps_the_best_input_when_the_best_trial_is_not_the_last() -> None:
    # lam = 0 from a 5x-off start with fixed parameters diverges: the best trial is an early one
    cfg = {**CONFIG, "controller": {"lam": 0.0, "mode": "ilc"}, "trial": {**CONFIG["trial"], "iterations": 6}}
    full, last = _runs(cfg)
    _assert_same_results(full, last)
    assert full.best_k < full.stopped_at, (full.best_k, full.stopped_at, full.status)
    assert not last.records[last.best_k].kept


def test_keep_must_be_all_or_last() -> None:
    exp = build(from_dict(CONFIG))
    with pytest.raises(ValueError, match=r"keep must be \"all\" or \"last\", got 'some'"):
        RunStepper(exp.problem, exp.law, exp.options, keep="some")


def test_the_cli_run_writes_every_trial_of_a_run_that_keeps_only_the_last(tmp_path: Path) -> None:
    toml = tmp_path / "keep.toml"
    toml.write_text(
        'name = "keep"\n[trial]\nduration = 2.0\niterations = 4\ntolerance = 0.0\nseed = 3\n'
        '[plant]\nkind = "mujoco"\nnoise_std = 1e-4\n'
    )
    out = tmp_path / "run"
    assert main(["run", "--config", str(toml), "--out", str(out), "--quiet", "--no-record"]) == 0
    full = build(from_dict(CONFIG)).run()
    with np.load(out / "trials.npz") as z:
        got = {k: z[k] for k in z.files}
    assert list(got) == ["t", "R", "best_input", "U", "Y", "E", "position", "velocity"]
    for key, name in (("U", "u"), ("Y", "y"), ("E", "e"), ("position", "position"), ("velocity", "velocity")):
        np.testing.assert_array_equal(got[key], full.stack(name))
        assert got[key].dtype == full.stack(name).dtype
    np.testing.assert_array_equal(got["best_input"], full.best_input)
    np.testing.assert_array_equal(got["R"], full.info.problem.reference)


def test_write_npz_lazy_writes_what_write_npz_writes_making_each_array_when_written(tmp_path: Path) -> None:
    rng = np.random.default_rng(0)
    arrays = {"a": rng.standard_normal((3, 4)), "b": np.arange(5), "c": np.array(2.5), "d": np.array(["x", "yz"])}
    write_npz(tmp_path / "eager.npz", **arrays)
    made: list[str] = []

    def maker(key: str):
        def make() -> np.ndarray:
            made.append(key)
            return arrays[key]

        return make

    write_npz_lazy(tmp_path / "lazy.npz", {k: maker(k) for k in arrays})
    assert made == list(arrays)
    with np.load(tmp_path / "eager.npz") as e, np.load(tmp_path / "lazy.npz") as z:
        assert z.files == e.files
        for k in e.files:
            assert z[k].dtype == e[k].dtype
            np.testing.assert_array_equal(z[k], e[k])
