"""Benchmark of the AILC engine (issue 2): trial, controller, update, dense solve, memory.

For each N in 1e3, 1e4, 1e5, 1e6 it runs, in a fresh subprocess (so peak memory is that
size's own), an AILC run on the MuJoCo plant on the fine grid (dt = 1 ms, T = N dt; the
paper's reference; Phat0 = [5, 5]; lambda = 0.9; 4 learning updates) and reports medians over
the informative iterations (k >= 1):

- ``trial_s``: one MuJoCo trial (``mujoco.rollout``, RK4, N steps);
- ``controller_s``: the controller's own work per iteration: identification, law update
  and convergence certificate (what ``TrialRecord.controller_seconds`` measures);
- ``update_s``: the learning update alone, ``U + (1 - lam) Ghat^-1 e`` (O(N));
- ``dense_s``: the same solve done as the paper's Appendix A with a dense lifted G (form
  G, forward substitution), only where it fits (N <= 1e4; G is 800 MB at 1e4);
- ``peak_mib``: peak resident memory of the subprocess (ru_maxrss), dense solve excluded
  (it runs in its own subprocess).

``--model`` prints instead the per-call cost of the nominal model's operations (issue 8:
the exact state-space engine against the old transfer-function filter), medians, for
N = 1e3, 1e4, 1e6 at dt = 1 ms: ``discretize``; ``simulate`` of a model already built;
discretize + simulate of a new model (what the identification pays per cost evaluation);
``discretize_with_sensitivity`` + ``Sensitivity.output``; discretize + ``lifted.solve``;
discretize + ``free_response``. It uses the public API only, so it also runs against an older
checkout (``PYTHONPATH=OLD/src python scripts/bench.py --model``).

The ratios the issue asks for are printed from this one run:
controller/trial at 1e4 (<= 0.25), dense/update at 1e4 (>= 1000), and the iteration time
(trial + controller) ratio t(1e6)/t(1e5) (<= 12, linear time). Timings on a shared machine
are noisy: the ratios come from one run, the times are medians.

    python scripts/bench.py            # table
    python scripts/bench.py --json     # one JSON object

``--examples`` benchmarks instead the issue-11 examples, the presets ``two-mass-servo`` (4
unknowns, norm-optimal law) and ``planar-arm`` (6 unknowns, inverse law), each N in its own
subprocess: the preset with ``trial.dt = --dt`` (default 1 ms, the MJCF timestep: one MuJoCo
step per sample), ``trial.duration = N dt``, 4 learning updates, no stopping tolerance. Trial 0
(U_0 = 0 from rest) carries no information; trial 1 runs the first identification (the global
search from the 5x-off start); trials 2-4 identify warm. Per N it reports the MuJoCo trial
(median of all trials), the controller time of trial 1 and the median of trials 2-4, each
split into identification, certificate and the law (the rest: nominal model, law prepare,
its Riccati gains, update), timed by wrapping the loop's ``identify`` and ``certify`` and the
Riccati recursion ``LQTracking.gains`` (the results are unchanged; the certificate runs before
the update and is the first to ask for the gains, which are counted as the law's), the
iteration time (trial + later controller; and trial + first controller) and the peak
resident memory (ru_maxrss); the runs keep only the last trial's arrays (``keep="last"``, as
``ailc-mj run``). Also the CPU times (``process_time``) of the trial and of the later
controller (``trial_cpu_s``, ``later_cpu_s``, ``iteration_cpu_s``), whose ratios move much
less with the machine's load than the wall times'. Ratios from the one run: later (and first) controller / trial at
1e4 (issue 11: <= 0.5 for the servo), iteration t(1e6)/t(1e5) (<= 12), peak at 1e6 (< 1 GiB).

    python scripts/bench.py --examples            # servo and arm, N = 1e4, 1e5, 1e6
    python scripts/bench.py --examples --dt 0.01  # the presets' own dt (10 MuJoCo steps/sample)
    python scripts/bench.py --examples --duration 10  # T = 10 s at every N: dt = timestep = T / N
    python scripts/bench.py --examples --duration 10 --sizes 10000 --presets two-mass-servo  # a subset
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import statistics
import subprocess
import sys
import time

SIZES = (1_000, 10_000, 100_000, 1_000_000)
DT = 0.001


def _config(n: int):
    from ailc_mj.config import preset_config, with_overrides

    return with_overrides(
        preset_config("paper-case1-fine"),
        {"trial.duration": n * DT, "trial.iterations": 4, "controller.lam": 0.9, "trial.tolerance": 0.0},
    )


def measure_one(n: int) -> dict[str, float]:
    """Run in a subprocess: trial and controller times, update time, peak memory."""
    import numpy as np

    from ailc_mj.experiment import build

    exp = build(_config(n))
    sol = exp.run()
    informative = [r for r in sol.records if r.k >= 1]
    trial_s = statistics.median(r.trial_seconds for r in informative)
    controller_s = statistics.median(r.controller_seconds for r in informative)
    last = sol.records[-1]
    update = exp.law.prepare(exp.problem.model(last.estimate))
    times = []
    for _ in range(7):
        t0 = time.perf_counter()
        update(last.u, last.e)
        times.append(time.perf_counter() - t0)
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
    assert np.all(np.isfinite(sol.rms))
    return {
        "n": n,
        "trial_s": trial_s,
        "controller_s": controller_s,
        "update_s": statistics.median(times),
        "peak_mib": peak,
        "final_rms_m": float(sol.rms[-1]),
    }


def measure_dense(n: int) -> dict[str, float]:
    """Run in a subprocess: Appendix A with a dense G (form it, forward-substitute)."""
    import numpy as np

    from ailc_mj.model import SpringMassDamper, lifted
    from ailc_mj.model.reference import reference

    model = SpringMassDamper(1.0).discretize((5.0, 5.0), DT)
    z = reference("paper", DT, n)
    times = []
    for _ in range(3):
        t0 = time.perf_counter()
        x = lifted.solve_dense(model, z)
        times.append(time.perf_counter() - t0)
    assert np.all(np.isfinite(x))
    return {"n": n, "dense_s": statistics.median(times)}


def measure_model() -> list[dict[str, float]]:
    """Per-call medians (s) of the model's operations at N = 1e3, 1e4, 1e6 (see module doc)."""
    import numpy as np

    from ailc_mj.model import SpringMassDamper, lifted

    def med(f, reps: int) -> float:
        ts = []
        for _ in range(reps):
            t0 = time.perf_counter()
            f()
            ts.append(time.perf_counter() - t0)
        return statistics.median(ts)

    fam = SpringMassDamper(1.0)
    rng = np.random.default_rng(0)
    p = np.array([0.1, 0.2])

    def fresh() -> np.ndarray:  # a new parameter point: nothing cached
        return p * (1.0 + 1e-9 * rng.random())

    rows = []
    for n in (1_000, 10_000, 1_000_000):
        reps = 200 if n <= 10_000 else 7
        u, x0 = rng.standard_normal(n), np.array([0.1, 0.0])
        built = fam.discretize(p, DT)
        y = built.simulate(u, x0)
        rows.append(
            {
                "n": n,
                "discretize_s": med(lambda: fam.discretize(fresh(), DT), reps),
                "simulate_s": med(lambda m=built, u=u, x0=x0: m.simulate(u, x0), reps),
                "new_simulate_s": med(lambda u=u, x0=x0: fam.discretize(fresh(), DT).simulate(u, x0), reps),
                "sensitivity_s": med(
                    lambda u=u, y=y, x0=x0: fam.discretize_with_sensitivity(fresh(), DT).output(u, y, x0), reps
                ),
                "solve_s": med(lambda y=y: lifted.solve(fam.discretize(fresh(), DT), y), reps),
                "free_response_s": med(lambda n=n, x0=x0: fam.discretize(fresh(), DT).free_response(x0, n), reps),
            }
        )
    return rows


EXAMPLES = ("two-mass-servo", "planar-arm")
EXAMPLE_SIZES = (10_000, 100_000, 1_000_000)


def measure_example(preset: str, n: int, dt: float, duration: float | None = None) -> dict[str, object]:
    """Run in a subprocess: one preset at N samples (see module doc), per-part controller times."""
    import numpy as np

    from ailc_mj.config import preset_config, with_overrides
    from ailc_mj.control import riccati
    from ailc_mj.experiment import build
    from ailc_mj.loop import stepper

    zero = {"identification": 0.0, "certificate": 0.0, "riccati": 0.0, "riccati_in_certificate": 0.0}
    spent = dict(zero)
    inside = {"certificate": False}

    def timed(name: str, f):
        def wrapper(*args, **kwargs):
            t0 = time.perf_counter()
            inside["certificate"] |= name == "certificate"
            try:
                return f(*args, **kwargs)
            finally:
                spent[name] += time.perf_counter() - t0
                if name == "riccati" and inside["certificate"]:
                    spent["riccati_in_certificate"] += time.perf_counter() - t0
                inside["certificate"] &= name != "certificate"

        return wrapper

    # the certificate runs before the update and is the first to ask for the norm-optimal
    # law's Riccati gains (cached, the update reuses them): they are the law's cost
    stepper.identify = timed("identification", stepper.identify)
    stepper.certify = timed("certificate", stepper.certify)
    riccati.LQTracking.gains = timed("riccati", riccati.LQTracking.gains)
    parts: list[dict[str, float]] = []
    peaks: list[float] = []  # ru_maxrss after each trial's controller

    class Parts:  # an observer: the time each part took in the trial just recorded
        def on_start(self, info: object) -> None: ...

        def on_trial(self, rec) -> None:
            cert = spent["certificate"] - spent["riccati_in_certificate"]
            rest = rec.controller_seconds - spent["identification"] - cert
            parts.append({"identification": spent["identification"], "certificate": cert, "law": rest})
            parts[-1]["riccati"] = spent["riccati"]
            peaks.append(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0)
            spent.update(zero)

        def on_finish(self, sol: object) -> None: ...

    over: dict[str, object] = {"trial.dt": dt, "trial.duration": n * dt, "trial.iterations": 4, "trial.tolerance": 0.0}
    if duration is not None:  # the same experiment sampled finer: dt = T / N, the MJCF timestep = dt
        dt = duration / n
        over.update({"trial.dt": dt, "trial.duration": duration, "plant.timestep": dt})
    cfg = with_overrides(preset_config(preset), over)
    exp = build(cfg)
    assert exp.problem.samples == n, (exp.problem.samples, n)
    # CPU time (process_time) of each trial and of the controller after it: on a shared
    # machine the wall times' ratios move with the load, the CPU times' much less
    cpu: dict[str, list[float]] = {"trial": [], "controller": [], "mark": [0.0]}
    run_trial = exp.plant.run_trial

    def cpu_trial(*args, **kwargs):
        c0 = time.process_time()
        try:
            return run_trial(*args, **kwargs)
        finally:
            cpu["trial"].append(time.process_time() - c0)
            cpu["mark"][0] = time.process_time()

    class CpuParts(Parts):
        def on_trial(self, rec) -> None:
            cpu["controller"].append(time.process_time() - cpu["mark"][0])
            super().on_trial(rec)

    exp.plant.run_trial = cpu_trial  # type: ignore[method-assign]
    sol = exp.run(observers=[CpuParts()], keep="last")  # as `ailc-mj run` does: older trials released
    recs = sol.records
    assert len(recs) == 5 and np.all(np.isfinite(sol.rms)), (sol.status, sol.message)
    later = range(2, len(recs))

    def med(key: str, ks) -> float:
        return statistics.median(parts[k][key] for k in ks)

    trial_s = statistics.median(r.trial_seconds for r in recs)
    trial_cpu = statistics.median(cpu["trial"])
    later_cpu = statistics.median(cpu["controller"][k] for k in later)
    first_s = recs[1].controller_seconds
    later_s = statistics.median(recs[k].controller_seconds for k in later)
    return {
        "preset": preset,
        "n": n,
        "dt": dt,
        "trial_s": trial_s,
        "first_s": first_s,
        "first_parts": parts[1],
        "later_s": later_s,
        "later_parts": {key: med(key, later) for key in parts[1]},
        "iteration_s": trial_s + later_s,
        "trial_cpu_s": trial_cpu,
        "later_cpu_s": later_cpu,
        "iteration_cpu_s": trial_cpu + later_cpu,
        "first_iteration_s": trial_s + first_s,
        "peak_mib": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0,
        "peak_after_trial_mib": peaks,
        "rms": [float(x) for x in sol.rms],
        "id_status": [r.id_status.value for r in recs],
    }


def run_examples(
    sizes: list[int], dt: float, duration: float | None, as_json: bool, presets: tuple[str, ...] = EXAMPLES
) -> None:
    """Each preset at each N in its own subprocess; the table, or one JSON object."""
    load = [os.getloadavg()]
    rows = []
    for preset in presets:
        for n in sizes:
            out = subprocess.run(
                [sys.executable, __file__, "--example", preset, str(n), "--dt", repr(dt)]
                + ([] if duration is None else ["--duration", repr(duration)]),
                capture_output=True,
                text=True,
                check=True,
            ).stdout
            rows.append(json.loads(out.strip().splitlines()[-1]))
            print(f"measured {preset} N = {n}", file=sys.stderr, flush=True)
    load.append(os.getloadavg())
    ratios: dict[str, float] = {}
    for preset in presets:
        by_n = {r["n"]: r for r in rows if r["preset"] == preset}
        if 10_000 in by_n:
            r = by_n[10_000]
            ratios[f"{preset}: later controller / trial at 1e4"] = r["later_s"] / r["trial_s"]
            ratios[f"{preset}: first controller / trial at 1e4"] = r["first_s"] / r["trial_s"]
        if 100_000 in by_n and 1_000_000 in by_n:
            a, b = by_n[100_000], by_n[1_000_000]
            ratios[f"{preset}: iteration t(1e6)/t(1e5)"] = b["iteration_s"] / a["iteration_s"]
            ratios[f"{preset}: first iteration t(1e6)/t(1e5)"] = b["first_iteration_s"] / a["first_iteration_s"]
            ratios[f"{preset}: MuJoCo trial t(1e6)/t(1e5)"] = b["trial_s"] / a["trial_s"]
            ratios[f"{preset}: iteration CPU t(1e6)/t(1e5)"] = b["iteration_cpu_s"] / a["iteration_cpu_s"]
            ratios[f"{preset}: MuJoCo trial CPU t(1e6)/t(1e5)"] = b["trial_cpu_s"] / a["trial_cpu_s"]
            ratios[f"{preset}: later controller t(1e6)/t(1e5)"] = b["later_s"] / a["later_s"]
            ratios[f"{preset}: peak MiB at 1e6"] = b["peak_mib"]
    if as_json:
        out = {"dt": dt, "duration": duration, "loadavg": load, "rows": rows, "ratios": ratios}
        print(json.dumps(out, indent=2))
        return
    grid = f"dt = {dt} s, MJCF timestep 1 ms" if duration is None else f"T = {duration} s, dt = timestep = T / N"
    print(f"{grid}; load average (1, 5, 15 min) {load[0]} before, {load[1]} after")
    head = ("preset", "N", "trial", "ctrl 1st", "(id/cert/law)", "ctrl later", "(id/cert/law)", "iter", "peak MiB")
    print("  ".join(f"{h:>14}" for h in head))
    for r in rows:
        fp, lp = r["first_parts"], r["later_parts"]
        split1 = "/".join(f"{fp[k]:.3g}" for k in ("identification", "certificate", "law"))
        split2 = "/".join(f"{lp[k]:.3g}" for k in ("identification", "certificate", "law"))
        print(
            f"{r['preset']:>14}  {r['n']:>14d}  {r['trial_s']:>14.4g}  {r['first_s']:>14.4g}  {split1:>14}  "
            f"{r['later_s']:>14.4g}  {split2:>14}  {r['iteration_s']:>14.4g}  {r['peak_mib']:>14.1f}"
        )
    for k, v in ratios.items():
        print(f"{k}: {v:.4g}")


def _subprocess(kind: str, n: int) -> dict[str, float]:
    out = subprocess.run(
        [sys.executable, __file__, f"--{kind}", str(n)], capture_output=True, text=True, check=True
    ).stdout
    return json.loads(out.strip().splitlines()[-1])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", action="store_true", help="print one JSON object")
    ap.add_argument("--one", type=int, help=argparse.SUPPRESS)
    ap.add_argument("--dense", type=int, help=argparse.SUPPRESS)
    ap.add_argument("--sizes", type=int, nargs="*", default=list(SIZES))
    ap.add_argument("--model", action="store_true", help="per-call cost of the model's operations instead")
    ap.add_argument("--examples", action="store_true", help="the servo and arm presets instead (issue 11)")
    ap.add_argument("--example", nargs=2, help=argparse.SUPPRESS)
    ap.add_argument("--presets", nargs="+", choices=EXAMPLES, default=list(EXAMPLES), help="--examples: these only")
    ap.add_argument("--dt", type=float, default=DT, help="control period of --examples [s] (default 0.001)")
    ap.add_argument("--duration", type=float, help="--examples at a fixed T [s]: dt = MJCF timestep = T / N")
    args = ap.parse_args()
    if args.example:
        print(json.dumps(measure_example(args.example[0], int(args.example[1]), args.dt, args.duration)))
        return
    if args.examples:
        sizes = list(EXAMPLE_SIZES) if args.sizes == list(SIZES) else args.sizes
        run_examples(sizes, args.dt, args.duration, args.json, tuple(args.presets))
        return
    if args.model:
        rows = measure_model()
        if args.json:
            print(json.dumps({"dt": DT, "rows": rows}, indent=2))
            return
        keys = [k for k in rows[0] if k != "n"]
        print(f"{'N':>8}  " + "  ".join(f"{k[:-2]:>14}" for k in keys) + "   [us]")
        for r in rows:
            print(f"{r['n']:>8d}  " + "  ".join(f"{r[k] * 1e6:>14.1f}" for k in keys))
        return
    if args.one:
        print(json.dumps(measure_one(args.one)))
        return
    if args.dense:
        print(json.dumps(measure_dense(args.dense)))
        return

    rows = []
    for n in args.sizes:
        row = _subprocess("one", n)
        row["dense_s"] = _subprocess("dense", n)["dense_s"] if n <= 10_000 else None
        row["iteration_s"] = row["trial_s"] + row["controller_s"]
        rows.append(row)
        if not args.json:
            print(f"measured N = {n}", file=sys.stderr, flush=True)
    by_n = {r["n"]: r for r in rows}
    ratios = {}
    if 10_000 in by_n:
        r = by_n[10_000]
        ratios["controller_over_trial_1e4"] = r["controller_s"] / r["trial_s"]
        ratios["dense_over_update_1e4"] = r["dense_s"] / r["update_s"]
    if 100_000 in by_n and 1_000_000 in by_n:
        ratios["iteration_1e6_over_1e5"] = by_n[1_000_000]["iteration_s"] / by_n[100_000]["iteration_s"]
        ratios["peak_mib_1e6"] = by_n[1_000_000]["peak_mib"]
    if args.json:
        print(json.dumps({"dt": DT, "rows": rows, "ratios": ratios}, indent=2))
        return
    head = ("N", "trial [s]", "controller [s]", "update [s]", "dense A [s]", "iteration [s]", "peak [MiB]")
    print("  ".join(f"{h:>14}" for h in head))
    for r in rows:
        dense = f"{r['dense_s']:>14.4g}" if r["dense_s"] is not None else f"{'-':>14}"
        print(
            f"{r['n']:>14d}  {r['trial_s']:>14.4g}  {r['controller_s']:>14.4g}  {r['update_s']:>14.4g}  "
            f"{dense}  {r['iteration_s']:>14.4g}  {r['peak_mib']:>14.1f}"
        )
    for k, v in ratios.items():
        print(f"{k}: {v:.4g}")


if __name__ == "__main__":
    main()
