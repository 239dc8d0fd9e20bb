"""Throughput of a campaign of each friction compensator against a PID campaign.

Issue 13's bar: a campaign of any compensator runs within 25 % of a PID campaign's throughput.
Each configuration runs the paper's second experiment's move (5 mm at 10 m/s², 1 s of record)
for one controller on 20 passes of 10 steps (200 steps, about 2 M control samples with the
warm-up steps), on all cores; the median wall time over the repeats is reported, and its ratio
to the PID's. Run from the repository root::

    python benches/bench_compensators.py            # 5 repeats
    python benches/bench_compensators.py --repeats 3
"""

from __future__ import annotations

import argparse
import os
import statistics
import time

import niasa


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeats", type=int, default=5)
    args = ap.parse_args()
    stage = niasa.Stage.als130h()
    pid = niasa.tunings.high_performance(stage)
    ctrls = niasa.compensators.defaults(stage, pid)
    move = niasa.profiles.point_to_point(5e-3, 10.0)
    pattern = niasa.StepPattern(5, 5, 20)
    samples = pattern.steps * round((move.duration + 1.0) * stage.sample_rate) * 11 // 10
    print(
        f"{pattern.steps} steps per campaign, {samples / 1e6:.2f} M samples, "
        f"{os.cpu_count()} cores, median of {args.repeats}"
    )
    base = None
    for name, ctrl in ctrls.items():
        times = []
        for k in range(args.repeats + 1):
            t0 = time.perf_counter()
            niasa.campaign(stage, {name: ctrl}, move, pattern, seed=k, progress=False)
            if k:
                times.append(time.perf_counter() - t0)
        med = statistics.median(times)
        base = base or med
        print(
            f"{name:14s} median {med:.3f} s  {samples / med / 1e6:5.1f} M samples/s  "
            f"throughput {base / med:.2f} × PID"
        )


if __name__ == "__main__":
    main()
