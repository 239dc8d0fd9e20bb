"""Benchmark of friction identification (issue 5).

Prints the median wall time of one identification (a 1 s decaying-sine profile at 8 kHz simulated
on the default ALS-130H under the factory PID, separation and Dahl fit), then times the paper's
Table 1 study: the full 900 runs with ``--full``, otherwise a subset extrapolated to 900 runs
(the output says which). Run: ``python benches/bench_identify.py [--full] [--workers N]``.
"""

from __future__ import annotations

import argparse
import os
import statistics
import time

import niasa
from niasa.identify import identification_run, profile_study


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--full", action="store_true", help="run all 900 runs of Table 1")
    ap.add_argument("--subset", type=int, default=20, help="runs per frequency when not --full")
    ap.add_argument("--repeat", type=int, default=7, help="repeats of the single identification")
    ap.add_argument("--workers", type=int, default=None, help="threads (default: CPUs)")
    args = ap.parse_args()

    stage = niasa.Stage.als130h()
    pid = niasa.tunings.factory(stage)
    identification_run(stage, pid, 16.0, seed=0)  # warm-up (imports, caches)
    times = []
    for seed in range(args.repeat):
        t0 = time.perf_counter()
        run = identification_run(stage, pid, 16.0, seed=seed)
        times.append(time.perf_counter() - t0)
    print(
        f"one identification (1 s profile at 8 kHz + fit): median {statistics.median(times):.3f} s "
        f"over {args.repeat} runs (min {min(times):.3f}, max {max(times):.3f}); "
        f"last: {run!r}"
    )

    runs = 300 if args.full else args.subset
    workers = args.workers or os.cpu_count()
    t0 = time.perf_counter()
    study = profile_study(stage, pid, runs=runs, seed=0, workers=workers)
    elapsed = time.perf_counter() - t0
    n = 3 * runs
    if args.full:
        print(f"Table 1 study, 900 runs, {workers} workers: {elapsed:.1f} s (measured)")
    else:
        print(
            f"Table 1 study: {n} runs in {elapsed:.1f} s with {workers} workers -> "
            f"{elapsed * 900 / n:.0f} s for 900 runs (extrapolated from {n} runs)"
        )
    print(study.table())


if __name__ == "__main__":
    main()
