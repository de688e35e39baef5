"""The first identification of a general model searches the whole box: a second exact solution
is reported ``unidentifiable`` (and not used) instead of one of the two picked by chance.

The two-mass servo measured at its load angle alone has two parameter sets with the same
output (README, "Any linear MJCF plant"): the truth and one with the inertias nearly swapped
(J_m 0.0339, J_l 0.0057). In a 10x box around the truth both lie inside; the preset's boxes
exclude the second.
"""

from __future__ import annotations

import dataclasses

import pytest

from ailc_mj import config as cfg
from ailc_mj.experiment import build
from ailc_mj.loop import IdOutcome

BOX_10X = {  # name: (bounds 10x around the truth, initial 5x off, as in the preset's pattern)
    "motor_armature": ((0.00096, 0.096), 0.048),
    "load_inertia": ((0.003, 0.3), 0.006),
}


def _servo(box: dict[str, tuple[tuple[float, float], float]]) -> cfg.ExperimentConfig:
    config = cfg.with_overrides(cfg.preset_config("two-mass-servo"), {"trial.iterations": 2})
    unknowns = tuple(
        dataclasses.replace(u, bounds=box[u.label][0], initial=box[u.label][1]) if u.label in box else u
        for u in config.unknowns
    )
    return dataclasses.replace(config, unknowns=unknowns)


@pytest.mark.slow
def test_two_exact_solutions_are_reported_unidentifiable_and_not_used() -> None:
    exp = build(_servo(BOX_10X))
    sol = exp.run()
    first = sol.records[1]
    assert first.id_status is IdOutcome.UNIDENTIFIABLE
    assert not first.estimate_accepted
    # the gain kept the initial estimate: no wrong "converged" model was used
    assert list(first.estimate) == list(exp.problem.initial_estimate)


@pytest.mark.slow
def test_inside_the_preset_boxes_the_first_fit_is_unique_and_converged() -> None:
    exp = build(_servo({}))
    sol = exp.run()
    first = sol.records[1]
    assert first.id_status is IdOutcome.CONVERGED and first.estimate_accepted
    truth = exp.true_params
    assert max(abs(first.estimate - truth) / truth) < 1e-3


@pytest.mark.slow
def test_the_search_keeps_only_the_best_fits_jacobian_and_gives_the_same_result(monkeypatch) -> None:
    # Each refinement's Jacobian is (rows x parameters): 92 MiB for the arm at N = 1e6. The
    # search keeps the best fit's alone; the result must be what keeping all of them gives.
    from ailc_mj.identification.multistart import Search

    def run() -> tuple[object, list[int]]:
        held: list[int] = []
        refine = Search.refine

        def counting(self: Search, *args: object, **kwargs: object) -> None:
            refine(self, *args, **kwargs)
            held.append(sum(f.jacobian is not None for f in self.fits))

        monkeypatch.setattr(Search, "refine", counting)
        sol = build(_servo({})).run()
        monkeypatch.setattr(Search, "refine", refine)
        return sol, held

    sol, held = run()
    assert len(held) >= 3 and max(held) == 1  # the uniqueness search refines several starts
    monkeypatch.setattr(Search, "_keep_best_jacobian", lambda self: None)
    every, held_all = run()
    assert max(held_all) > 1  # the check above can fail: without the drop, more are held
    for a, b in zip(sol.records, every.records, strict=True):
        assert a.id_status is b.id_status
        assert a.estimate.tobytes() == b.estimate.tobytes()
        assert a.std_errors.tobytes() == b.std_errors.tobytes()
        assert a.rms_error == b.rms_error
