"""The paper experiments' settling statistics with their Monte-Carlo standard errors, to compare
two builds (a change of the core's arithmetic must move them by less than their standard error).

Runs both of the paper's step experiments at full size on the default stage (Experiment 1:
factory PID and PID+NIASA, 250 steps of 5 mm at 1 m/s²; Experiment 2: high-performance
PID+AFF and PID+AFF+NIASA, 500 steps at 10 m/s²; 3 s record, seed 0) and writes, per law and
tolerance, the restricted mean [s], its Monte-Carlo standard error std/√n [s] and the unsettled
count. Run once per build, then compare::

    python scripts/paper_statistics.py run before.json      # with the old build installed
    python scripts/paper_statistics.py run after.json       # with the new one
    python scripts/paper_statistics.py compare before.json after.json
"""

from __future__ import annotations

import argparse
import json
import math
import sys

RECORD = 3.0  # [s], the report's record (niasa.reproduce.exp_settling.RECORD)


def run(path: str) -> None:
    import niasa
    from niasa._files import atomic_write

    stage = niasa.Stage.als130h()
    experiments = {
        "exp1": (niasa.tunings.factory(stage), niasa.profiles.point_to_point(5e-3, 1.0), 25),
        "exp2": (
            niasa.tunings.high_performance(stage),
            niasa.profiles.point_to_point(5e-3, 10.0),
            50,
        ),
    }
    out: dict[str, dict[str, float | int]] = {}
    for exp, (pid, move, passes) in experiments.items():
        ctrls = {"PID": pid, "PID+NIASA": niasa.tunings.niasa_for(pid)}
        res = niasa.campaign(
            stage,
            ctrls,
            move,
            niasa.StepPattern(5, 5, passes),
            seed=0,
            record=RECORD,
            progress=False,
        )
        for (law, tol), row in res.summary().iterrows():
            out[f"{exp} {law} {tol}"] = {
                "mean": float(row["mean"]),
                "se": float(row["std"]) / math.sqrt(float(row["n"])),
                "unsettled": int(row["unsettled"]),
            }
    with atomic_write(path) as f:
        f.write(json.dumps(out, indent=1) + "\n")


def compare(before: str, after: str) -> int:
    with open(before, encoding="utf-8") as f:
        a = json.load(f)
    with open(after, encoding="utf-8") as f:
        b = json.load(f)
    worst = 0.0
    print(f"{'statistic':32s} {'before ms':>10s} {'after ms':>10s} {'Δ ms':>8s} {'SE ms':>7s} Δ/SE")
    for key in a:
        d = b[key]["mean"] - a[key]["mean"]
        se = a[key]["se"]
        ratio = abs(d) / se if se > 0 else (0.0 if d == 0 else math.inf)
        worst = max(worst, ratio)
        print(
            f"{key:32s} {1e3 * a[key]['mean']:10.2f} {1e3 * b[key]['mean']:10.2f} "
            f"{1e3 * d:8.2f} {1e3 * se:7.2f} {ratio:.2f}"
            f"  unsettled {a[key]['unsettled']}→{b[key]['unsettled']}"
        )
    print(f"largest |Δ|/SE: {worst:.2f}")
    return 0 if worst < 1.0 else 1


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    r = sub.add_parser("run")
    r.add_argument("out")
    c = sub.add_parser("compare")
    c.add_argument("before")
    c.add_argument("after")
    args = ap.parse_args()
    if args.cmd == "run":
        run(args.out)
        return 0
    return compare(args.before, args.after)


if __name__ == "__main__":
    sys.exit(main())
