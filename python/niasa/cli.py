"""The ``niasa`` command.

* ``niasa reproduce [--quick] [--out DIR] [--seed N] [--jobs N]``: every experiment of the paper
  on the embedded default stage, written as a report (see :mod:`niasa.reproduce`).
* ``niasa`` alone: a short demonstration — the paper's first experiment's move, 5 mm at 1 m/s²
  on the ALS-130H model, under the factory PID and under PID + NIASA (tau_d = 0.01 s,
  sigma_hat = 4 N/µm, fc_hat = 0.6 N), with the settling times to ±3 … ±100 nm.
"""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Sequence

import numpy as np

from niasa import profiles, tunings
from niasa._checks import SEED_LIMIT
from niasa.metrics import DEFAULT_TOLERANCES
from niasa.simulation import simulate
from niasa.stage import Stage


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="niasa",
        description="Settling of a 5 mm move of the default stage (ALS-130H model) under the "
        "factory PID and PID + NIASA. `niasa reproduce --help`: the paper's whole evaluation.",
    )
    p.add_argument("--seed", type=int, default=0, help="first noise seed (default 0)")
    p.add_argument("--steps", type=int, default=10, help="moves per controller (default 10)")
    p.add_argument("--record", type=float, default=2.5, help="record after start [s] (default 2.5)")
    return p


def _reproduce_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="niasa reproduce",
        description="Run every experiment of the paper on the default stage and write a report "
        "(report.html, report.md, PNG figures, results.json).",
    )
    p.add_argument("--quick", action="store_true", help="reduced counts (a few minutes)")
    p.add_argument("--out", default="niasa-report", help="output directory (default niasa-report)")
    p.add_argument("--seed", type=int, default=0, help="seed of every random draw (default 0)")
    p.add_argument("--jobs", type=int, default=None, help="worker threads (default: all cores)")
    p.add_argument(
        "--only",
        action="append",
        default=None,
        metavar="SLUG",
        help="run only this section (repeatable; `--list` prints the slugs)",
    )
    p.add_argument("--list", action="store_true", help="print the section slugs and exit")
    p.add_argument(
        "--format",
        choices=("png", "svg", "pdf"),
        default="png",
        help="figure file format (default png)",
    )
    p.add_argument("--dpi", type=int, default=100, help="raster figure resolution (default 100)")
    p.add_argument("--no-progress", action="store_true", help="no progress bars")
    return p


def _reproduce(argv: Sequence[str]) -> int:
    from niasa.reproduce import EXPERIMENTS, reproduce

    args = _reproduce_parser().parse_args(argv)
    names = [n for n, _, _ in EXPERIMENTS]
    if args.list:
        for name, title, _ in EXPERIMENTS:
            print(f"{name:20s} {title}")
        return 0
    for name in args.only or []:
        if name not in names:
            print(
                f"niasa reproduce: unknown section {name!r}; one of: {' '.join(names)}",
                file=sys.stderr,
            )
            return 2
    if not 10 <= args.dpi <= 1200:
        print("niasa reproduce: --dpi must be in [10, 1200]", file=sys.stderr)
        return 2
    if args.jobs is not None and args.jobs < 1:
        print("niasa reproduce: --jobs must be >= 1", file=sys.stderr)
        return 2
    if not 0 <= args.seed < SEED_LIMIT:
        print("niasa reproduce: --seed must be an integer in [0, 2**64)", file=sys.stderr)
        return 2
    from niasa.errors import ParameterError
    from niasa.reproduce import check_out

    try:
        check_out(args.out)
    except ParameterError as e:
        print(f"niasa reproduce: --out: {e}", file=sys.stderr)
        return 2
    rep = reproduce(
        args.out,
        quick=args.quick,
        seed=args.seed,
        jobs=args.jobs,
        progress=False if args.no_progress else None,
        only=args.only,
        figure_format=args.format,
        dpi=args.dpi,
    )
    print(
        f"niasa reproduce: {len(rep.sections)} sections in {rep.settings['seconds']:.0f} s; "
        f"report written to {args.out}/report.html"
    )
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``niasa`` console command."""
    argv = list(sys.argv[1:] if argv is None else argv)
    if argv and argv[0] == "reproduce":
        return _reproduce(argv[1:])
    args = _parser().parse_args(argv)
    if args.steps < 1:
        print("niasa: --steps must be >= 1", file=sys.stderr)
        return 2
    if not 0 <= args.seed <= SEED_LIMIT - args.steps:
        print("niasa: --seed must be an integer >= 0 (and seed + steps <= 2**64)", file=sys.stderr)
        return 2
    if not (np.isfinite(args.record) and 0 < args.record <= 3600):
        print("niasa: --record must be a duration in (0, 3600] s", file=sys.stderr)
        return 2
    stage = Stage.als130h()
    pid = tunings.factory(stage)
    controllers = {"PID": pid, "PID+NIASA": tunings.niasa_for(pid)}
    move = profiles.point_to_point(5e-3, 1.0)
    tols = np.array(DEFAULT_TOLERANCES)
    print("niasa: 5 mm at 1 m/s² on the ALS-130H model (8 kHz, 61 pm encoder, noise on)")
    print(f"factory PID: kp = {pid.kp:.4g} N/m, ki = {pid.ki:.4g} N/(m·s), kd = {pid.kd:.4g} N·s/m")
    print(
        f"{args.steps} moves per controller, seeds {args.seed}…{args.seed + args.steps - 1}, "
        f"record {args.record} s\n"
    )
    means = {}
    t0 = time.perf_counter()
    for name, ctrl in controllers.items():
        ts = np.array(
            [
                simulate(stage, ctrl, move, args.record, seed=args.seed + k).settling_time(tols)
                for k in range(args.steps)
            ]
        )
        means[name] = ts
    elapsed = time.perf_counter() - t0
    header = "tolerance   " + "".join(f"{n:>22}" for n in controllers) + "   reduction"
    print(header)
    print("-" * len(header))
    for j, tol in enumerate(round(t * 1e9) for t in DEFAULT_TOLERANCES):
        cells = []
        mean = {}
        for name in controllers:
            col = means[name][:, j]
            ok = np.isfinite(col)
            mean[name] = col[ok].mean() if ok.any() else np.nan
            std = col[ok].std() if ok.sum() > 1 else 0.0
            miss = f" ({(~ok).sum()} unsettled)" if (~ok).any() else ""
            cells.append(f"{mean[name] * 1e3:8.1f} ± {std * 1e3:6.1f} ms{miss}")
        red = 100 * (1 - mean["PID+NIASA"] / mean["PID"])
        print(f"±{tol:>3} nm    " + "".join(f"{c:>22}" for c in cells) + f"   {red:7.1f} %")
    n = 2 * args.steps * round(args.record * stage.sample_rate)
    print(
        f"\n{n} control samples in {elapsed:.2f} s ({n / elapsed / 1e6:.1f} M samples/s); "
        "settling time counted from the end of the commanded move, mean ± std over the moves "
        "that settled within the record."
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
