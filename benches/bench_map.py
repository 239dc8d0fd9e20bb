"""Wall-clock benchmark of a robustness map (issue 24's performance target).

What it measures
----------------
The wall-clock time (``time.perf_counter``) of one ``niasa.sweep`` of PID+NIASA on the default
stage (factory PID, experiment 1's 5 mm move at 1 m/s², plant friction drawn from Table 2's
spread): an ``N × N`` grid over σ̂/σ (0.1…4) × τ_d (2…50 ms), every point a paired campaign of
``10 × passes`` steps with a 1 s record. The target (issue 24) is a 30 × 30 map of 100-step
campaigns within 60 s on 2 cores. Printed: the grid, the control samples simulated, the time,
the throughput (M samples/s in total and per worker), the time the outcome classification took
(its re-simulations of unsettled steps, on the same pool) and the outcome counts.

Also printed: the process's CPU time (user + system, all threads) and the load average, as
the machine is shared. A process's first sweep pays its lazy imports (pandas for the tables,
and any other module first needed then) on one thread, seconds on a shared machine: a one-point
sweep before the map pays them, and its time is printed apart, so that the map's time and CPU
per wall second are those of the map.

With ``--compare``: a plain ``niasa.campaign`` of the same number of steps (the paper's
PID+NIASA, one controller, ``size² × passes`` passes), which shows what the sweep adds to the
campaign machinery. With ``--tune``: the share of a tune's time spent outside
the training campaigns (constraint checks, sampler, bookkeeping), which issue 24 wants below
5 %.

How to run
----------
From the repository root, with niasa installed (``pip install -e '.[tune]'``)::

    python benches/bench_map.py                 # the issue's 30 × 30 × 100 steps
    python benches/bench_map.py --size 10 --passes 10 --compare --tune
"""

from __future__ import annotations

import argparse
import os
import resource
import sys
import time

import niasa
import numpy as np
from niasa.campaigns.laws import tunable

BUDGET_S = 60.0
"""Issue 24's target for the 30 × 30 map of 100-step campaigns on 2 cores [s]."""


def cpu_seconds() -> float:
    """CPU time of this process so far, user + system, every thread [s]."""
    use = resource.getrusage(resource.RUSAGE_SELF)
    return use.ru_utime + use.ru_stime


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--size", type=int, default=30, help="grid points per axis (default 30)")
    p.add_argument("--passes", type=int, default=10, help="passes of 5+5 steps (default 10)")
    p.add_argument("--workers", type=int, default=None, help="threads (default: all cores)")
    p.add_argument("--tune", action="store_true", help="also measure a tune's overhead")
    p.add_argument(
        "--compare", action="store_true", help="also run a plain campaign of as many steps"
    )
    args = p.parse_args()

    stage = niasa.Stage.als130h()
    pid = niasa.tunings.factory(stage)
    move = niasa.profiles.point_to_point(5e-3, 1.0)
    law = tunable(stage, pid)["PID+NIASA"]
    fc = law.default["fc_ratio"]

    def build(sigma_ratio: float, tau_d: float):
        return stage, law.make(sigma_ratio=sigma_ratio, fc_ratio=fc, tau_d=tau_d)

    grid = {
        "sigma_ratio": np.geomspace(0.1, 4.0, args.size),
        "tau_d": np.geomspace(2e-3, 50e-3, args.size),
    }
    sweep_module = sys.modules["niasa.campaigns.sweep"]  # the package's `sweep` is the function
    spent = {"classify": 0.0, "campaigns": 0.0}

    def timed(key, real):
        def wrapper(*a, **k):
            t0 = time.perf_counter()
            try:
                return real(*a, **k)
            finally:
                spent[key] += time.perf_counter() - t0

        return wrapper

    sweep_module.classify_points = timed("classify", sweep_module.classify_points)
    sweep_module.run_points = timed("campaigns", sweep_module.run_points)
    pattern = niasa.StepPattern(5, 5, args.passes)
    # A process's first sweep also pays its lazy imports (pandas, ...), one thread for seconds:
    # timed here, apart from the map.
    t0 = time.perf_counter()
    one = {k: v[:1] for k, v in grid.items()}
    niasa.sweep(build, one, move, niasa.StepPattern(1, 1, 1), record=1.0, progress=False)
    print(f"first-call set-up (imports, a 2-step sweep): {time.perf_counter() - t0:.1f} s")
    spent.update(classify=0.0, campaigns=0.0)
    print(f"load average before: {' '.join(f'{x:.2f}' for x in os.getloadavg())}")
    c0, t0 = cpu_seconds(), time.perf_counter()
    res = niasa.sweep(build, grid, move, pattern, record=1.0, workers=args.workers, progress=False)
    elapsed, cpu = time.perf_counter() - t0, cpu_seconds() - c0
    workers = args.workers or os.cpu_count() or 1
    steps = args.size**2 * (pattern.steps + pattern.passes)  # with one warm-up step per pass
    samples = steps * round((move.duration + 1.0) * stage.sample_rate)
    print(f"map {args.size} x {args.size}, {pattern.steps} steps per point, 1 s record")
    print(f"  {samples / 1e9:.3f} G control samples in {elapsed:.1f} s on {workers} workers")
    print(
        f"  {samples / elapsed / 1e6:.1f} M samples/s ({samples / elapsed / 1e6 / workers:.1f} "
        "per worker)"
    )
    print(
        f"  of which campaigns {spent['campaigns']:.1f} s, outcome classification (re-simulated "
        f"unsettled steps) {spent['classify']:.1f} s, the rest (summaries, table) "
        f"{elapsed - spent['campaigns'] - spent['classify']:.1f} s"
    )
    print(f"  CPU time {cpu:.1f} s ({samples / cpu / 1e6:.1f} M samples per CPU-second)")
    print(f"  outcomes: {res.table['outcome'].value_counts().to_dict()}")
    if args.size == 30 and args.passes == 10:
        verdict = "within" if elapsed <= BUDGET_S else "over"
        print(f"  {verdict} the {BUDGET_S:g} s target")
    if args.compare:
        plain = niasa.StepPattern(5, 5, pattern.passes * args.size**2)
        ctrl = law.make(**law.default)
        c0, t0 = cpu_seconds(), time.perf_counter()
        niasa.campaign(
            stage,
            {"PID+NIASA": ctrl},
            move,
            plain,
            record=1.0,
            workers=args.workers,
            progress=False,
        )
        wall, cpu = time.perf_counter() - t0, cpu_seconds() - c0
        print(
            f"plain campaign, {plain.steps} steps of one controller: {wall:.1f} s "
            f"({samples / wall / 1e6:.1f} M samples/s), CPU {cpu:.1f} s "
            f"({samples / cpu / 1e6:.1f} M samples per CPU-second)"
        )
    print(f"load average after: {' '.join(f'{x:.2f}' for x in os.getloadavg())}")
    if args.tune:
        t = niasa.tune(
            lambda **q: (stage, law.make(**q)),
            law.space,
            move,
            budget=40,
            validation_pattern=niasa.StepPattern(1, 1, 1),
            workers=args.workers,
            progress=False,
        )
        total = t.timing["seconds"]
        other = total - t.timing["campaign_seconds"]
        own = other - t.timing["sampler_seconds"]
        print(
            f"tune, 40 trials of the default training pattern: {total:.1f} s; outside the "
            f"training campaigns {other:.2f} s ({100 * other / total:.1f} %): the sampler "
            f"(asking, telling) {t.timing['sampler_seconds']:.2f} s, the constraint checks "
            f"{t.timing['constraint_seconds']:.3f} s, and with niasa's other bookkeeping "
            f"{own:.3f} s ({100 * own / total:.1f} %)"
        )


if __name__ == "__main__":
    main()
