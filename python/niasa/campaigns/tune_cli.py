"""``niasa tune``: one law of the shoot-out tuned on a stage, validated out of sample, exported.

The law's free parameters, search space and default rule are :func:`niasa.campaigns.laws.
tunable`'s (the same model information for every model-based law); the tuning is
:func:`niasa.tune`. :mod:`niasa.cli` calls :func:`main` with its own parser class, usage error
and writers (``cli``), so that both commands treat arguments and files alike without this
module importing the command line back.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from typing import Any

from niasa import profiles, tunings

_EPILOG = """examples:
  niasa tune --budget 12 --passes 1 --validation-passes 2 --record 0.5
  niasa tune --stage my_stage.toml --law "PID+NIASA" --storage study.journal \
             --out history.csv --controller-out tuned.toml --figure tune.png

A rerun with the same --storage resumes the study (and extends it to a larger --budget)."""


def _parser(cli: Any) -> argparse.ArgumentParser:
    p = cli._Parser(
        prog="niasa tune",
        description="Tune one law (default PID+NIASA: σ̂/σ, fĉ/fc, τ_d) on a stage with the "
        "objective, budget and constraints every law gets; validate the best against the "
        "law's default rule on fresh draws. Units are SI (m, s, N, A).",
        epilog=_EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("--stage", metavar="FILE", help="stage TOML (Stage.save); default ALS-130H")
    p.add_argument("--law", default="PID+NIASA", help="law of the shoot-out (default PID+NIASA)")
    p.add_argument("--budget", type=int, default=40, help="trials (default 40)")
    p.add_argument("--objective", default="mean", choices=["mean", "p95", "cvar"])
    p.add_argument("--tolerance", type=float, default=3e-9, help="tolerance [m] (default 3e-9)")
    p.add_argument("--passes", type=int, default=2, help="training passes of 3+3 steps")
    p.add_argument("--validation-passes", type=int, default=5, help="passes of 5+5 steps")
    p.add_argument("--record", type=float, default=1.0, help="record per step [s] (default 1)")
    p.add_argument("--distance", type=float, default=5e-3, help="move [m] (default 5e-3)")
    p.add_argument("--accel", type=float, default=1.0, help="acceleration [m/s²] (default 1)")
    p.add_argument("--seed", type=int, default=0, help="training seed (validation: seed + 1)")
    p.add_argument("--sampler", default="auto", choices=["auto", "tpe", "de"])
    p.add_argument("--storage", metavar="FILE", help="optuna journal file (resumable study)")
    p.add_argument("--jobs", type=int, default=None, help="worker threads (default: all)")
    p.add_argument("--out", metavar="FILE", help="trial history: .csv or .parquet")
    p.add_argument("--controller-out", metavar="FILE", help="the tuned controller's TOML")
    p.add_argument("--figure", metavar="FILE", help="trial history figure: .png, .svg or .pdf")
    return p


def _run(args: argparse.Namespace, cli: Any) -> None:
    from niasa.campaigns import StepPattern, tune
    from niasa.campaigns.censored import format_summary
    from niasa.campaigns.laws import tunable
    from niasa.stage import Stage

    _Usage = cli._Usage

    stage = Stage.load(args.stage) if args.stage else Stage.als130h()
    if stage.friction is None:
        raise _Usage("the stage has no friction model: nothing to tune a compensator for")
    pid = tunings.factory(stage)
    laws = tunable(stage, pid)
    if args.law not in laws:
        raise _Usage(f"--law {args.law!r}: one of {', '.join(laws)}")
    law = laws[args.law]
    if not law.space:
        raise _Usage(f"--law {args.law!r} has no free parameter to tune")

    def build(**params: float) -> tuple[Any, Any]:
        return stage, law.make(**params)

    res = tune(
        build,
        law.space,
        profiles.point_to_point(args.distance, args.accel),
        StepPattern(3, 3, args.passes),
        objective=args.objective,
        tolerance=args.tolerance,
        budget=args.budget,
        seed=args.seed,
        validation_seed=args.seed + 1,
        validation_pattern=StepPattern(5, 5, args.validation_passes),
        baseline=law.default,
        record=args.record,
        sampler=args.sampler,
        storage=args.storage,
        workers=args.jobs,
        progress=False,
    )
    print(repr(res))
    print(f"{args.law}: " + ", ".join(f"{k} = {v:.4g}" for k, v in res.best.items()))
    print("validation (fresh draws and noise; baseline: the law's default rule):")
    if res.validation is None:  # validate=True above: always run
        raise AssertionError("niasa tune: the validation did not run")
    summary = res.validation.results["nominal"].summary()
    print(format_summary(summary)[["unsettled", "mean", "median", "p95"]].to_string())
    cli._table(res.history, args.out, "history")
    if args.controller_out is not None:
        law.make(**res.best).save(args.controller_out)
        print(f"tuned controller written to {args.controller_out}")
    cli._figure(lambda: res.plot(), args.figure)


def main(argv: Sequence[str], cli: Any) -> int:
    """``niasa tune ARGS``; exit code 2 and one line on a bad argument. ``cli`` is the
    :mod:`niasa.cli` module (its ``_Parser``, ``_Usage``, ``_table``, ``_figure``)."""
    from niasa.errors import NiasaError

    try:
        args = _parser(cli).parse_args(argv)
        _run(args, cli)
    except cli._Usage as e:
        print(f"niasa tune: {e}", file=sys.stderr)
        return 2
    except (NiasaError, OSError, ImportError) as e:
        print(f"niasa tune: {e}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("niasa tune: interrupted", file=sys.stderr)
        return 130
    return 0
