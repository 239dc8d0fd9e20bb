"""Instructions per control sample of a robustness map's campaigns, for callgrind (load-free).

What it measures
----------------
The work of one point of ``bench_map.py``'s map (PID+NIASA on the default stage, factory PID,
the 5 mm move at 1 m/s², friction drawn per step, 1 s record) as its campaign runs it: chains
of one controller, ``4 N`` of them, in executor batches of up to eight run in lock-step (the
four-lane plant kernel, which a campaign of one or two passes per controller never reaches).
Run it under valgrind for ``N`` and ``2N``; the difference of the instruction counts over the
difference of control samples (``4 N`` chains of 11 steps of 9131 samples) is the build's
instructions per sample of a map (the interpreter's start-up, the imports and the set-up
cancel)::

    valgrind --tool=callgrind --branch-sim=yes python benches/icount_map.py 1
    valgrind --tool=callgrind --branch-sim=yes python benches/icount_map.py 2

``--branch-sim=yes`` adds callgrind's branch counts and its predictor's mispredictions (a
simple bimodal table: it mispredicts loop exits and patterns that a processor learns, so read
its mispredictions as the branches that depend on the data). A build with symbols and line
tables (``CARGO_PROFILE_RELEASE_DEBUG=line-tables-only CARGO_PROFILE_RELEASE_STRIP=none``,
the extension from ``target/release/lib_core.so``) lets ``callgrind_annotate`` say where.

The point is chosen by ``--sigma-ratio`` and ``--tau-d`` [s] (default: one that settles;
``--sigma-ratio 4 --tau-d 7.248e-3`` hunts at about 380 Hz).
"""

from __future__ import annotations

import argparse
import warnings

import niasa
from niasa.campaigns.laws import tunable


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("batches", type=int, help="N: 4 N chains (10 steps + warm-up each)")
    p.add_argument("--sigma-ratio", type=float, default=0.91461, help="sigma_hat / sigma [-]")
    p.add_argument("--tau-d", type=float, default=0.013797, help="design time constant [s]")
    args = p.parse_args()
    stage = niasa.Stage.als130h()
    law = tunable(stage, niasa.tunings.factory(stage))["PID+NIASA"]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", niasa.errors.ModelWarning)  # a map goes beyond it
        ctrl = law.make(
            sigma_ratio=args.sigma_ratio, fc_ratio=law.default["fc_ratio"], tau_d=args.tau_d
        )
        res = niasa.campaign(
            stage,
            {"point": ctrl},
            niasa.profiles.point_to_point(5e-3, 1.0),
            niasa.StepPattern(5, 5, 4 * args.batches),
            record=1.0,
            workers=1,
            progress=False,
        )
    print(res.summary().iloc[0, 0])


if __name__ == "__main__":
    main()
