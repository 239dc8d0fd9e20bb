"""Wall-clock benchmark of a swept-sine loop transmission (issue 4's performance target).

What it measures
----------------
The median wall-clock time (``time.perf_counter``, after one warm-up sweep) of
``niasa.loop_transmission`` on the default stage (``Stage.als130h()``, friction and noise on)
under the factory PID: 40 log-spaced frequencies from 5 Hz to 2 kHz at a drive of 5 % of max
output, default settle and measurement times. The target is at most 2 s on the 2-core CI machine.
Also printed: the same sweep on one thread, and the number of control samples simulated.

How to run
----------
From the repository root, with niasa installed (``pip install -e .``)::

    python benches/bench_sweep.py             # 7 sweeps
    python benches/bench_sweep.py --repeat 3  # fewer
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import time

import niasa
import numpy as np

BUDGET_S = 2.0


def _time(fn, repeat: int) -> list[float]:
    fn()  # warm-up
    out = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        out.append(time.perf_counter() - t0)
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--repeat", type=int, default=7, help="timed sweeps (default 7)")
    args = parser.parse_args(argv)

    stage = niasa.Stage.als130h()
    pid = niasa.tunings.factory(stage)
    freqs = np.geomspace(5.0, 2000.0, 40)
    lt = niasa.loop_transmission(stage, pid, 0.05, freqs)
    from niasa.frequency.sweep import _plan

    samples = sum(
        p.n_settle + p.n_meas
        for p in (_plan(float(f), stage.sample_rate, 0.5, 0.5, 5) for f in freqs)
    )
    all_cores = _time(lambda: niasa.loop_transmission(stage, pid, 0.05, freqs), args.repeat)
    one = _time(lambda: niasa.loop_transmission(stage, pid, 0.05, freqs, workers=1), args.repeat)
    med, med1 = statistics.median(all_cores), statistics.median(one)
    print(f"niasa {niasa.__version__}, Python {sys.version.split()[0]}, {os.cpu_count()} cores")
    print(f"sweep: 40 frequencies 5 Hz - 2 kHz, drive 5 %, {samples} control samples")
    print(f"  crossover {lt.crossover_hz:.1f} Hz, phase margin {lt.phase_margin_deg:.1f} deg")
    print(f"  all cores : median {med:.3f} s  (min {min(all_cores):.3f}, max {max(all_cores):.3f})")
    print(f"  one thread: median {med1:.3f} s  ({samples / med1 / 1e6:.1f} M samples/s)")
    print(f"  budget {BUDGET_S:.1f} s: {'met' if med <= BUDGET_S else 'MISSED'}")
    return 0 if med <= BUDGET_S else 1


if __name__ == "__main__":
    raise SystemExit(main())
