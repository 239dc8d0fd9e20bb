"""Issue 23's measurement: the mended default set and NPID against the PID and PID + NIASA, and
against niasa 0.2's rules, on the Dahl, LuGre and Maxwell-slip plants of the report's section 13
(paired shoot-out, friction drawn per step, noise on), with the shaped-reference baseline
("PID + shaped ref.", ``niasa.campaigns.shootout.shaped_reference``) whose times, as every row's,
count from the end of the unshaped move.

Prints, per experiment, plant and compensator, the mean settling time [ms] at ±3, ±10 and
±100 nm with every unsettled step counted at the record (a lower bound of the true mean), and
the unsettled count. Run from the repository root::

    python benches/rivals_shootout.py                 # 5 passes of 10 steps, 3 s record
    python benches/rivals_shootout.py --passes 10 --exp exp1
"""

from __future__ import annotations

import argparse

import niasa
import numpy as np
import pandas as pd
from niasa.campaigns.shootout import shaped_reference
from niasa.reproduce.exp_plants import matched_models

TOLERANCES = (3e-9, 10e-9, 100e-9)
SHAPED = "PID + shaped ref."


def _old_rules(stage: niasa.Stage, pid: niasa.Pid, crossover: float) -> dict[str, object]:
    """niasa 0.2's default rules (before issue 23), for comparison."""
    dahl = stage.friction
    band = dahl.fc / dahl.sigma
    return {
        "FF (0.2 rule)": niasa.FrictionFeedforward(pid, dahl, "measured"),
        "DOB (0.2 rule)": niasa.DisturbanceObserver(
            pid, stage.mass, 0.2 * crossover, "keep", 2, False
        ),
        "reset (0.2 rule)": niasa.ResetPid(pid, band, "every"),
        "VGI (0.2 rule)": niasa.VariableGainIntegral(pid, band, 1.0 + 4e6 / pid.kp),
        "dither (0.2 rule)": niasa.Dither(pid, 0.1 * dahl.fc, 1000.0),
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--passes", type=int, default=5)
    ap.add_argument("--record", type=float, default=3.0)
    ap.add_argument("--exp", choices=("exp1", "exp2", "both"), default="both")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--old", action="store_true", help="add niasa 0.2's rules")
    args = ap.parse_args()
    stage = niasa.Stage.als130h()
    plants = matched_models(stage)
    exps = {
        "exp1": (niasa.tunings.factory(stage), niasa.profiles.point_to_point(5e-3, 1.0)),
        "exp2": (niasa.tunings.high_performance(stage), niasa.profiles.point_to_point(5e-3, 10.0)),
    }
    for key, (pid, move) in exps.items():
        if args.exp not in (key, "both"):
            continue
        ctrls = niasa.compensators.defaults(stage, pid)
        shaped, shaped_move = shaped_reference(stage, pid, move)
        ctrls[SHAPED] = shaped
        if args.old:
            crossover = niasa.frequency.crossover_hz(stage, pid)
            ctrls.update(_old_rules(stage, pid, crossover))
        res = niasa.shootout(
            stage,
            ctrls,
            move,
            plants,
            niasa.StepPattern(5, 5, args.passes),
            seed=args.seed,
            record=args.record,
            moves={SHAPED: shaped_move},
            progress=False,
        )
        steps = res.steps
        rows = []
        for (plant, comp), g in steps.groupby(["plant", "controller"], sort=False):
            row: dict[str, object] = {"plant": plant, "compensator": comp}
            for tol in TOLERANCES:
                col = f"settling_{tol * 1e9:.0f}nm"
                t = g[col].to_numpy()
                row[f"±{tol * 1e9:.0f} nm"] = (
                    f"{np.mean(np.where(np.isfinite(t), t, args.record)) * 1e3:.0f} / "
                    f"{int(np.sum(~np.isfinite(t)))}"
                )
            rows.append(row)
        print(
            f"\n{key}: {len(steps) // (len(ctrls) * len(plants))} steps per cell, record "
            f"{args.record:g} s; mean [ms] from the end of the unshaped move (unsettled at the "
            f"record) / unsettled count; {SHAPED}'s move ends "
            f"{res.offsets[SHAPED] * 1e3:.1f} ms later"
        )
        print(pd.DataFrame(rows).to_string(index=False))
        for name in ("variable gain", "DOB", "dither", "NPID"):
            print(f"  {name}: {ctrls[name]!r}")


if __name__ == "__main__":
    main()
