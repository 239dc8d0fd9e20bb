"""Instructions per control sample of a batch of eight chains, for callgrind (load-free).

What it measures
----------------
One executor task of a campaign (``niasa.campaigns.run._run_batch``: eight PID+NIASA chains of
ten steps on the default stage, 0.3 s record, metrics at six tolerances) in one of three forms:

``equal``
    every chain's steps 5 mm up and back (the lanes' steps end together);
``unequal``
    each step of each chain of its own length (1–9 mm, drawn once), so the lanes' steps end at
    different samples: a lane whose step ends begins its next at once beside the others;
``alone``
    the ``unequal`` chains, each in a batch of its own (one lane).

Run it under valgrind for ``R`` = 1 and 2 repetitions; the difference of the instruction
counts over the samples of one repetition (printed) is the build's instructions per sample
(the interpreter's start-up, the imports and the set-up cancel)::

    valgrind --tool=callgrind python benches/icount_lanes.py unequal 1
    valgrind --tool=callgrind python benches/icount_lanes.py unequal 2

``--variant`` changes one thing, to see what it costs: ``pid`` (the base PID instead of
PID+NIASA), ``quiet`` (no sensor or force noise), ``unquantised`` (no encoder quantisation).
"""

from __future__ import annotations

import argparse
import dataclasses

import niasa
import numpy as np
from niasa.campaigns.run import _ChainTask, _run_batch  # one executor task, as a campaign runs it

TOLERANCES = np.array([3e-9, 5e-9, 10e-9, 20e-9, 50e-9, 100e-9])  # [m]
RECORD = 0.3  # [s]


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("mode", choices=["equal", "unequal", "alone"])
    p.add_argument("repetitions", type=int)
    p.add_argument("--variant", choices=["", "pid", "quiet", "unquantised"], default="")
    args = p.parse_args()
    stage = niasa.Stage.als130h()
    ctrl: niasa.Pid | niasa.Niasa = niasa.Niasa(
        niasa.tunings.factory(stage), tau_d=0.01, sigma_hat=4e6, fc_hat=0.6
    )
    if args.variant == "pid":
        ctrl = niasa.tunings.factory(stage)
    elif args.variant == "quiet":
        stage = dataclasses.replace(stage, sensor_noise=0.0, force_noise=0.0)
    elif args.variant == "unquantised":
        stage = dataclasses.replace(stage, encoder_resolution=0.0)
    move = niasa.profiles.point_to_point(5e-3, 1.0)

    def task(i: int, distances: np.ndarray) -> _ChainTask:
        """Chain ``i``: steps of ``distances`` [m], alternately up and back."""
        signs = np.where(np.arange(len(distances)) % 2 == 0, 1.0, -1.0)
        targets = np.cumsum(distances * signs)
        n = len(targets)
        return _ChainTask(
            "c", i, stage, ctrl, 0.0, targets, [None] * n, [True] * n, move, RECORD,
            TOLERANCES, 3e-9, 0.1, 1000 + i, "f64",
        )  # fmt: skip

    rng = np.random.default_rng(1)
    if args.mode == "equal":
        tasks = [task(i, np.full(10, 5e-3)) for i in range(8)]
    else:
        tasks = [task(i, rng.uniform(1e-3, 9e-3, 10)) for i in range(8)]
    samples = sum(
        round((2 * np.sqrt(abs(d) / move.accel) + RECORD) * stage.sample_rate)
        for t in tasks
        for d in np.diff(np.concatenate([[0.0], t.targets]))
    )
    for _ in range(args.repetitions):
        if args.mode == "alone":
            for t in tasks:
                _run_batch([t])
        else:
            _run_batch(tasks)
    print("control samples per repetition", samples)


if __name__ == "__main__":
    main()
