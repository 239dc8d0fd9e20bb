"""Wall-clock benchmark of `niasa.campaign` at the size of the paper's second experiment.

What it measures
----------------
The paper's second experiment at full size: 500 steps of 5 mm at 10 m/s² (50 passes of 5 steps
up and 5 back) for each of two controllers — the high-performance PID with acceleration
feedforward, and the same with NIASA (tau_d = 0.01 s, sigma_hat = 4 N/µm, fc_hat = 0.6 N) — on
the default stage with noise and drawn friction, 1 s of record after each move, settling
metrics at six tolerances included. That is 2 × 500 × (46 ms + 1 s) × 8 kHz ≈ 8.4 million
control samples, plus one unrecorded warm-up step per chain (another 10 %).

Prints the median wall-clock time over the repeats, per executor configuration, and the control
samples per second. Run from the repository root::

    python benches/bench_campaign.py            # 5 repeats
    python benches/bench_campaign.py --repeats 3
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
    ctrls = {"PID+AFF": pid, "PID+AFF+NIASA": niasa.tunings.niasa_for(pid)}
    move = niasa.profiles.point_to_point(5e-3, 10.0)
    pattern = niasa.StepPattern(5, 5, 50)
    per_step = round((move.duration + 1.0) * stage.sample_rate)
    recorded = 2 * pattern.steps * per_step
    simulated = recorded * 11 // 10
    print(
        f"paper experiment 2 at full size: {2 * pattern.steps} steps, {recorded / 1e6:.2f} M "
        f"recorded samples ({simulated / 1e6:.2f} M with warm-up steps), "
        f"{os.cpu_count()} cores, median of {args.repeats}"
    )
    for workers in sorted({1, os.cpu_count() or 1}):
        times = []
        for k in range(args.repeats + 1):
            t0 = time.perf_counter()
            niasa.campaign(stage, ctrls, move, pattern, seed=k, workers=workers, progress=False)
            if k:  # the first run warms up
                times.append(time.perf_counter() - t0)
        med = statistics.median(times)
        print(
            f"workers={workers}: median {med:.3f} s (min {min(times):.3f}, max {max(times):.3f})"
            f" -> {simulated / med / 1e6:.1f} M samples/s"
        )


if __name__ == "__main__":
    main()
