"""Issue 11's global-search check on the examples' own data and boxes: for each preset
(two-mass servo, planar arm), the noise-free run's first informative trial (trial 1: U_1 and
Y_1 as the MuJoCo plant measured them) is identified again from ``--starts`` (200) starts drawn
log-uniform over the preset's whole box (each unknown's bounds), with the options the loop
uses for that first fit (the uniqueness search included, as ``LoopOptions.unique_first``
switches it on for a first identification). A start *reaches the global minimum* when every
parameter ends within ``1e-6`` relative of the MJCF's truth (noise-free data: the truth is the
minimum, cost 0 to rounding). Printed: the rate, the misses' statuses (none may be
``converged``), the statuses of all, and time per identification.

    python scripts/preset_starts.py [--starts 200] [--presets two-mass-servo planar-arm]
"""

from __future__ import annotations

import argparse
import statistics
import time
from collections import Counter
from concurrent.futures import ProcessPoolExecutor
from dataclasses import replace

import numpy as np

from ailc_mj import config as cfg
from ailc_mj.experiment import build
from ailc_mj.identification import TrialData, identify

_CACHE: dict[str, tuple] = {}


def _trial_one(name: str):
    """The preset's experiment and its noise-free trial 1 (U_1, Y_1, x0)."""
    if name not in _CACHE:
        exp = build(cfg.with_overrides(cfg.preset_config(name), {"trial.iterations": 1}))
        sol = exp.run()
        rec = sol.records[1]
        _CACHE[name] = (exp, TrialData(rec.u, rec.y, rec.x0 if exp.options.x0_known else None))
    return _CACHE[name]


def one(args: tuple[str, int]) -> tuple[bool, str, float, list[float]]:
    """Identify trial 1 from start ``seed``: (at the truth, status, seconds, relative errors)."""
    name, seed = args
    exp, data = _trial_one(name)
    opts = exp.options.identification
    lo, hi = opts.scaling.lower, opts.scaling.upper
    rng = np.random.default_rng([11, seed])
    start = np.exp(rng.uniform(np.log(lo), np.log(hi)))
    id_opts = replace(opts, check_uniqueness=bool(exp.options.unique_first))
    p = exp.problem
    t0 = time.perf_counter()
    ident = identify(
        [data], family=p.family, dt=p.dt, initial=start, options=id_opts, method=p.discretization, order=p.taylor_order
    )
    seconds = time.perf_counter() - t0
    rel = np.abs(ident.params / exp.true_params - 1)
    return bool(np.all(rel <= 1e-6)), ident.status.value, seconds, rel.tolist()


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--starts", type=int, default=200)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--presets", nargs="+", default=["two-mass-servo", "planar-arm"])
    a = ap.parse_args()
    for name in a.presets:
        exp, _ = _trial_one(name)
        opts = exp.options.identification
        box = ", ".join(
            f"{n} [{lo:.4g}, {hi:.4g}]"
            for n, lo, hi in zip(exp.problem.param_names, opts.scaling.lower, opts.scaling.upper, strict=True)
        )
        t0 = time.perf_counter()
        with ProcessPoolExecutor(a.workers) as pool:
            res = list(pool.map(one, [(name, s) for s in range(a.starts)]))
        hits = sum(r[0] for r in res)
        misses = [r for r in res if not r[0]]
        print(f"== {name}: {a.starts} starts log-uniform over the box {box}; {time.perf_counter() - t0:.0f} s")
        print(
            f"   reach the global minimum (every parameter within 1e-6 of the truth): "
            f"{hits}/{a.starts} = {hits / a.starts:.1%}"
        )
        print(
            f"   misses' statuses: {dict(Counter(r[1] for r in misses))}; misses reported converged: "
            f"{sum(r[1] == 'converged' for r in misses)}"
        )
        print(f"   all statuses: {dict(Counter(r[1] for r in res))}")
        for seed, r in enumerate(res):
            if not r[0]:
                print(
                    f"   miss: start {seed}, status {r[1]}, "
                    f"relative errors {np.array2string(np.array(r[3]), precision=2)}"
                )
        worst = max(max(r[3]) for r in res if r[0]) if hits else float("nan")
        print(
            f"   largest relative error among the hits: {worst:.2g}; time per identification median / max: "
            f"{statistics.median(r[2] for r in res):.2f} / {max(r[2] for r in res):.2f} s"
        )


if __name__ == "__main__":
    main()
