"""Issue 11's noise check on the examples' own runs: each preset (two-mass servo, planar arm)
with sensor noise ``--noise`` (1e-4 rad, known to the identification) on every output, AILC
lambda = 0.5 from the presets' 5x-off start, over ``--seeds`` (50) seeds. For every trial
whose identification was accepted, and per parameter, is the estimate within 2 of its standard
errors of the truth? Printed per trial: the share of seeds covered for the worst parameter and
for all parameters at once, and the z-scores' spread (their SD should be near 1 when the
standard errors are right).

    python scripts/noise_coverage.py [--seeds 50] [--presets two-mass-servo planar-arm]

Each run is the preset exactly as ``ailc-mj run --preset NAME --noise-std 1e-4 --seed S``
would run it (``--iterations`` learning updates), in-process, no files written.
"""

from __future__ import annotations

import argparse
import time
from concurrent.futures import ProcessPoolExecutor

import numpy as np

from ailc_mj import config as cfg
from ailc_mj.experiment import build


def one(args: tuple[str, int, float, int]) -> tuple[list[np.ndarray], list[bool], list[str]]:
    """z-scores ``(estimate - truth) / SE`` per trial (np,), accepted flags, statuses."""
    name, seed, noise, iterations = args
    config = cfg.with_overrides(
        cfg.preset_config(name),
        {"plant.noise_std": noise, "controller.noise_std": noise, "trial.seed": seed, "trial.iterations": iterations},
    )
    exp = build(config)
    sol = exp.run()
    truth = exp.true_params
    z = [(r.estimate - truth) / r.std_errors for r in sol.records]
    return z, [r.estimate_accepted for r in sol.records], [r.id_status.value for r in sol.records]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=50)
    ap.add_argument("--noise", type=float, default=1e-4)
    ap.add_argument("--iterations", type=int, default=4)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--presets", nargs="+", default=["two-mass-servo", "planar-arm"])
    a = ap.parse_args()
    for name in a.presets:
        t0 = time.perf_counter()
        with ProcessPoolExecutor(a.workers) as pool:
            res = list(pool.map(one, [(name, s, a.noise, a.iterations) for s in range(a.seeds)]))
        exp = build(cfg.preset_config(name))
        names = exp.problem.param_names
        print(f"== {name}: {a.seeds} seeds, noise {a.noise:g} on every output, {time.perf_counter() - t0:.0f} s")
        n_trials = len(res[0][0])
        for k in range(n_trials):
            zs = np.array([r[0][k] for r in res if r[1][k]])
            status = sorted({r[2][k] for r in res})
            if zs.size == 0:
                print(f"   trial {k}: no accepted identification ({status})")
                continue
            inside = np.abs(zs) <= 2.0
            per = inside.mean(axis=0)
            worst = int(np.argmin(per))
            print(
                f"   trial {k}: {len(zs)} accepted ({status}); within 2 SE per parameter "
                + ", ".join(f"{n} {p:.0%}" for n, p in zip(names, per, strict=True))
                + f"; worst {names[worst]} {per[worst]:.0%}; all at once {inside.all(axis=1).mean():.0%}; "
                f"z SD per parameter {np.array2string(zs.std(axis=0), precision=2)}"
            )


if __name__ == "__main__":
    main()
