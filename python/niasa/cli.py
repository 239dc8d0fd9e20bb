"""The ``niasa`` command.

* ``niasa --version``;
* ``niasa simulate``, ``niasa campaign``, ``niasa shootout``, ``niasa identify LOG``: the
  workflow on your own stage (``--stage FILE``, the TOML of :meth:`niasa.Stage.save`) and
  controllers (``--controller FILE``, the TOML of a controller's ``save``), writing tables as
  CSV or Parquet and figures as PNG/SVG/PDF (exit code 2 and one line on a bad argument);
* ``niasa tune``: one law tuned on your stage, validated out of sample
  (:mod:`niasa.campaigns.tune_cli`);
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
from pathlib import Path
from typing import Any, NoReturn

import numpy as np

from niasa import profiles, tunings
from niasa._checks import SEED_LIMIT
from niasa._files import atomic_path, distinct, writable_parent
from niasa.friction import Dahl
from niasa.metrics import DEFAULT_TOLERANCES
from niasa.simulation import simulate
from niasa.stage import Stage


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="niasa",
        description="Settling of a 5 mm move of the default stage (ALS-130H model) under the "
        "factory PID and PID + NIASA. Commands: simulate, campaign, shootout, identify LOG "
        "(each with --help and examples); `niasa reproduce --help`: the paper's whole "
        "evaluation.",
    )
    from niasa._core import __version__

    p.add_argument("--version", action="version", version=f"niasa {__version__}")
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
    try:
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
    except KeyboardInterrupt:
        print("niasa reproduce: interrupted; the previous report is unchanged", file=sys.stderr)
        return 130
    except ParameterError as e:  # e.g. a file put into --out while the report ran
        print(f"niasa reproduce: {e}", file=sys.stderr)
        return 2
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
    if argv and argv[0] == "tune":
        from niasa.campaigns.tune_cli import main as tune

        return tune(argv[1:], sys.modules[__name__])
    if argv and argv[0] == "export":
        return _export(argv[1:])
    if argv and argv[0] in COMMANDS:
        return _command(argv[0], argv[1:])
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


# -- the workflow commands ---------------------------------------------------------------


class _Usage(Exception):
    """A bad argument: one line on stderr, exit code 2."""


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> NoReturn:  # one line, no usage block
        raise _Usage(f"{message} (see {self.prog} --help)")


_EXAMPLES = {
    "simulate": """examples:
  niasa simulate                                 # 5 mm at 1 m/s², ALS-130H, factory PID
  niasa simulate --controller niasa --out trace.csv --figure error.png
  niasa simulate --stage my_stage.toml --controller my_pid.toml --distance 1e-3 \
                 --out trace.parquet""",
    "campaign": """examples:
  niasa campaign --passes 2 --out steps.csv --summary summary.csv
  niasa campaign --stage my_stage.toml --controller PID=pid --controller NIASA=niasa \
                 --controller MINE=my_ctrl.toml --figure settling.png""",
    "shootout": """examples:
  niasa shootout --passes 1 --out shootout.parquet --table table.csv --figure shootout.png
  niasa shootout --stage my_stage.toml --controller pid --controller niasa --out steps.csv

Without --controller: every compensator at its default rule (the report's section 13).""",
    "identify": """examples:
  niasa identify log.csv                          # t, position, current columns in SI units
  niasa identify log.csv --stage my_stage.toml --position-unit counts --resolution 61e-12 \
                 --time-column time --out fit.csv --figure fit.png""",
}

_TABLES = (".csv", ".parquet", ".pq")
_FIGURES = (".png", ".svg", ".pdf")

COMMANDS = tuple(_EXAMPLES)
"""The workflow commands."""


def _command_parser(name: str) -> argparse.ArgumentParser:
    helps = {
        "simulate": "Simulate one point-to-point move and report its settling times.",
        "campaign": "Run a Monte-Carlo step campaign of one or more controllers.",
        "shootout": "Run every compensator of the shoot-out on the Dahl, LuGre and Maxwell-slip "
        "plants.",
        "identify": "Identify Dahl friction from a motion log (time, position, motor current).",
    }
    p = _Parser(
        prog=f"niasa {name}",
        description=helps[name] + " Units are SI (m, s, N, A).",
        epilog=_EXAMPLES[name],
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument(
        "--stage", metavar="FILE", help="stage TOML (Stage.save); default: the ALS-130H model"
    )
    p.add_argument("--no-noise", action="store_true", help="zero the stage's noise")
    if name == "identify":
        p.add_argument("log", metavar="LOG", help="log file (.csv or .npz)")
        p.add_argument("--time-column", default="t", help="time column (default t)")
        p.add_argument("--position-column", default="position", help="position column")
        p.add_argument("--current-column", default="current", help="current column")
        p.add_argument("--time-unit", help="s, ms, us (default: header, else s)")
        p.add_argument("--position-unit", help="m, mm, um, nm, counts (default: header, else m)")
        p.add_argument("--current-unit", help="A, mA (default: header, else A)")
        p.add_argument("--resolution", type=float, help="encoder resolution [m/count]")
    else:
        p.add_argument(
            "--controller",
            action="append",
            metavar="[NAME=]SPEC",
            help="pid (factory PID), niasa (PID + NIASA set from the stage's friction as the "
            "paper set it: Niasa.for_stage) or a controller TOML file; repeatable in campaign "
            "and shootout (default: pid and niasa)",
        )
        p.add_argument("--distance", type=float, default=5e-3, help="move [m] (default 5e-3)")
        p.add_argument("--accel", type=float, default=1.0, help="acceleration [m/s²] (default 1)")
        p.add_argument("--seed", type=int, default=0, help="seed (default 0)")
    if name == "simulate":
        p.add_argument("--duration", type=float, default=0.6, help="record [s] (default 0.6)")
    if name in ("campaign", "shootout"):
        p.add_argument("--passes", type=int, default=2, help="passes of the pattern (default 2)")
        p.add_argument("--record", type=float, default=1.0, help="record per step [s]")
        p.add_argument("--jobs", type=int, default=None, help="worker threads (default: all)")
    p.add_argument("--out", metavar="FILE", help="table: .csv or .parquet")
    if name in ("campaign", "shootout"):
        p.add_argument(
            "--table",
            "--summary",
            dest="summary",
            metavar="FILE",
            help="summary table: .csv or .parquet",
        )
    p.add_argument("--figure", metavar="FILE", help="figure: .png, .svg or .pdf")
    return p


def _stage(args: argparse.Namespace) -> Stage:
    stage = Stage.load(args.stage) if args.stage else Stage.als130h()
    return stage.without_noise() if args.no_noise else stage


def _niasa(pid: Any, stage: Stage) -> Any:
    """``--controller niasa``: PID + NIASA set from the stage's friction as the paper set it
    from its own (``Niasa.for_stage``: on the default stage exactly the paper's 4 N/µm and
    0.6 N); the paper's preset on a friction-free stage."""
    from niasa.control import Niasa

    if stage.friction is None:
        return tunings.niasa_for(pid)
    return Niasa.for_stage(pid, stage)


def _controller_file(spec: str) -> str | None:
    """The file a ``--controller [NAME=]SPEC`` reads, or None for a built-in name."""
    what = spec.rpartition("=")[2]
    return None if what.lower() in _BUILTIN else what


_BUILTIN = ("pid", "niasa")
"""``--controller`` names of the built-in controllers (factory PID, PID + NIASA)."""


def _controllers(args: argparse.Namespace, stage: Stage, many: bool) -> dict[str, Any]:
    from niasa._model import read
    from niasa.control import CONTROLLERS

    pid = tunings.factory(stage)
    builtin = {"pid": ("PID", pid), "niasa": ("PID+NIASA", _niasa(pid, stage))}
    specs = args.controller or (["pid", "niasa"] if many else ["pid"])
    if not many and len(specs) > 1:
        raise _Usage("give one --controller")
    out: dict[str, Any] = {}
    for spec in specs:
        name, _, what = spec.rpartition("=")
        if what.lower() in builtin:
            default_name, ctrl = builtin[what.lower()]
        else:
            ctrl = read(what)
            if not isinstance(ctrl, CONTROLLERS):
                raise _Usage(f"--controller {what}: not a controller file (kind {ctrl.kind})")
            default_name = Path(what).stem
        label = name or default_name
        if label in out:
            raise _Usage(
                f"--controller {spec}: the name {label!r} is given twice; give each controller "
                "its own NAME= (the results are labelled by name)"
            )
        out[label] = ctrl
    return out


def _table(df: Any, path: str | None, what: str) -> None:
    if path is None:
        return
    low = path.lower()
    if low.endswith(".csv"):
        with atomic_path(path) as tmp:
            df.to_csv(tmp)
    elif low.endswith((".parquet", ".pq")):
        from niasa._extras import require

        require("pyarrow", "parquet", f"writing {what} as Parquet")
        with atomic_path(path) as tmp:
            df.to_parquet(tmp)
    else:
        raise _Usage(f"{path}: a table is written as .csv or .parquet")
    print(f"{what} written to {path}")


def _figure(draw: Any, path: str | None) -> None:
    if path is None:
        return
    if not path.lower().endswith((".png", ".svg", ".pdf")):
        raise _Usage(f"{path}: a figure is written as .png, .svg or .pdf")
    import matplotlib

    matplotlib.use("Agg")
    fig = draw()
    fig = getattr(fig, "figure", fig)
    with atomic_path(path) as tmp:
        fig.savefig(tmp)  # niasa's figures lay themselves out, legends inside
    print(f"figure written to {path}")


def _settling_figure(trace: Any, name: str) -> Any:
    """The error after the move twice: |error| on a log axis with the tolerance bands (where
    settling is read), and the error itself (the move's transient)."""
    from niasa._plot import figure_and_axes

    fig, (ax_log, ax_lin) = figure_and_axes(None, nrows=2, ncols=1, sharex=True, figsize=(7, 6))
    t = trace.t - trace.move_end
    keep = t >= 0
    ax_log.semilogy(t[keep], np.maximum(np.abs(trace.error[keep]), 1e-12) * 1e9, lw=0.7)
    for k, (tol, ts) in enumerate(
        zip(DEFAULT_TOLERANCES, trace.settling_time(np.array(DEFAULT_TOLERANCES)), strict=True)
    ):
        color = f"C{k + 1}"
        shown = "not settled" if not np.isfinite(ts) else f"{ts * 1e3:.1f} ms"
        ax_log.axhline(tol * 1e9, color=color, lw=0.8, ls="--", label=f"±{tol * 1e9:g} nm: {shown}")
        if np.isfinite(ts):
            ax_log.axvline(ts, color=color, lw=0.6, ls=":")
    ax_log.set_ylabel("|position error| [nm]")
    ax_log.set_title(f"{name}: settling after the move")
    ax_log.legend(fontsize="small", loc="upper left", bbox_to_anchor=(1.01, 1.0))
    ax_log.grid(True, which="both", alpha=0.3)
    trace.plot(ax=ax_lin)
    return fig


def _check_paths(name: str, args: argparse.Namespace) -> None:
    """Before any work: every output's directory exists and takes files, no output is an
    input, and no two outputs are the same file (:class:`ParameterError` naming the option)."""
    inputs: dict[str, str | None] = {"--stage": args.stage}
    if name == "identify":
        inputs["LOG"] = args.log
    for spec in getattr(args, "controller", None) or []:
        inputs[f"--controller {spec}"] = _controller_file(spec)
    outputs = {
        "--out": args.out,
        "--table": getattr(args, "summary", None),
        "--figure": args.figure,
    }
    for option, path in outputs.items():
        if path is not None:
            writable_parent(path, option)
    distinct(inputs, outputs)


def _print_statistics(summary: Any) -> None:
    """Settling statistics as the user reads them: the unsettled count beside every one."""
    from niasa.campaigns.censored import format_summary

    print(
        "settling times [ms]; unsettled steps are counted at the record (mean ≥: a lower "
        "bound), median and p95 are Kaplan–Meier (> record: not reached)"
    )
    print(format_summary(summary)[["unsettled", "mean", "median", "p95"]].to_string())


def _move(args: argparse.Namespace) -> Any:
    return profiles.point_to_point(args.distance, args.accel)


def _simulate(args: argparse.Namespace) -> None:
    stage = _stage(args)
    ((name, ctrl),) = _controllers(args, stage, many=False).items()
    trace = simulate(stage, ctrl, _move(args), args.duration, seed=args.seed)
    print(f"{name}: {ctrl!r}")
    print(repr(trace))
    for tol, t in zip(
        DEFAULT_TOLERANCES, trace.settling_time(np.array(DEFAULT_TOLERANCES)), strict=True
    ):
        shown = "not settled" if not np.isfinite(t) else f"{t * 1e3:.2f} ms"
        print(f"  settling to ±{tol * 1e9:g} nm: {shown}")
    _table(trace.to_pandas(), args.out, "trace")
    _figure(lambda: _settling_figure(trace, name), args.figure)


def _campaign(args: argparse.Namespace) -> None:
    from niasa.campaigns import StepPattern, campaign

    stage = _stage(args)
    ctrls = _controllers(args, stage, many=True)
    res = campaign(
        stage,
        ctrls,
        _move(args),
        StepPattern(passes=args.passes),
        seed=args.seed,
        record=args.record,
        in_position_window=min(0.5, args.record),
        workers=args.jobs,
        progress=False,
    )
    print(repr(res))
    _print_statistics(res.summary())
    _table(res.steps, args.out, "steps")
    _table(res.summary(), args.summary, "summary")
    _figure(lambda: res.plot(), args.figure)


def _shootout(args: argparse.Namespace) -> None:
    from niasa.campaigns import StepPattern, shootout
    from niasa.campaigns.shootout import rivals
    from niasa.reproduce.exp_plants import matched_models

    stage = _stage(args)
    if not isinstance(stage.friction, Dahl):
        raise _Usage("the stage's friction must be a Dahl model (the nominal plant)")
    move = _move(args)
    moves: dict[str, Any] = {}
    if args.controller:
        ctrls = _controllers(args, stage, many=True)
    else:  # every compensator at its default rule and the shaped baseline, as section 13
        ctrls, moves = rivals(stage, tunings.factory(stage), move)
    res = shootout(
        stage,
        ctrls,
        move,
        matched_models(stage),
        StepPattern(passes=args.passes),
        seed=args.seed,
        record=args.record,
        in_position_window=min(0.5, args.record),
        workers=args.jobs,
        progress=False,
        moves=moves,
    )
    print(repr(res))
    _print_statistics(res.table())
    if args.out is not None:
        if not args.out.lower().endswith((".parquet", ".pq")):
            _table(res.steps, args.out, "steps")
        else:
            res.save(args.out)
            print(f"shoot-out written to {args.out}")
    _table(res.table(), args.summary, "table")
    _figure(lambda: res.plot(), args.figure)


def _identify(args: argparse.Namespace) -> None:
    import pandas as pd

    from niasa.identify import friction_from_motion
    from niasa.io import load_log

    stage = _stage(args)
    log = load_log(
        args.log,
        time_column=args.time_column,
        position_column=args.position_column,
        current_column=args.current_column,
        time_unit=args.time_unit,
        position_unit=args.position_unit,
        current_unit=args.current_unit,
        resolution=args.resolution,
    )
    if args.stage is None:
        print(
            f"niasa identify: no --stage given: assuming the ALS-130H model (mass "
            f"{stage.mass:g} kg, force constant {stage.force_constant:g} N/A); the fit scales "
            "with both, give --stage FILE for your own",
            file=sys.stderr,
        )
    sep = friction_from_motion(log.t, log.position, log.current, stage)
    fit = sep.fit()
    print(repr(log))
    print(repr(fit))
    _table(pd.DataFrame([fit.to_dict()]), args.out, "fit")
    _figure(lambda: fit.plot(), args.figure)


def _command(name: str, argv: Sequence[str]) -> int:
    from niasa.errors import NiasaError

    runners = {
        "simulate": _simulate,
        "campaign": _campaign,
        "shootout": _shootout,
        "identify": _identify,
    }
    try:
        args = _command_parser(name).parse_args(argv)
        for option in ("out", "summary"):  # refuse a format before the work, not after it
            path = getattr(args, option, None)
            if path is not None and not path.lower().endswith(_TABLES):
                raise _Usage(f"--{option} {path}: a table is written as .csv or .parquet")
        if args.figure is not None and not args.figure.lower().endswith(_FIGURES):
            raise _Usage(f"--figure {args.figure}: a figure is written as .png, .svg or .pdf")
        _check_paths(name, args)
        runners[name](args)
    except _Usage as e:
        print(f"niasa {name}: {e}", file=sys.stderr)
        return 2
    except (NiasaError, OSError, ImportError, MemoryError) as e:
        print(f"niasa {name}: {e}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"niasa {name}: interrupted", file=sys.stderr)
        return 130
    return 0


# -- niasa export ------------------------------------------------------------------------


def _export_parser() -> argparse.ArgumentParser:
    p = _Parser(
        prog="niasa export",
        description="Write a controller's per-sample coefficients for a drive running "
        "niasa-control (crates/niasa-control-ffi/include/niasa_control.h): a C header with the "
        "parameter-struct initialiser, or JSON (SI and per count). See niasa.export.",
        epilog="""examples:
  niasa export --controller niasa --format c --out niasa_params.h
  niasa export --stage my_stage.toml --controller my_pid.toml --precision f64 --format json""",
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument(
        "--stage", metavar="FILE", help="stage TOML (Stage.save); default: the ALS-130H model"
    )
    p.add_argument(
        "--controller",
        action="append",
        metavar="SPEC",
        help="pid (factory PID), niasa (PID + NIASA from the stage's friction) or a controller "
        "TOML file (default: pid)",
    )
    p.add_argument("--precision", choices=("f32", "f64"), default="f32", help="default f32")
    p.add_argument("--format", choices=("c", "json"), default="c", help="default c")
    p.add_argument("--name", default="niasa_params", help="C variable name (default niasa_params)")
    p.add_argument("--out", metavar="FILE", help="output file (default: standard output)")
    return p


def _export(argv: Sequence[str]) -> int:
    """``niasa export``: exit code 2 and one line on a bad argument."""
    import json

    from niasa._files import atomic_write
    from niasa.errors import NiasaError
    from niasa.export import c_header, export

    try:
        args = _export_parser().parse_args(argv)
        inputs = {"--stage": args.stage}
        for spec in args.controller or []:
            inputs[f"--controller {spec}"] = _controller_file(spec)
        if args.out is not None:
            writable_parent(args.out, "--out")
        distinct(inputs, {"--out": args.out})
        stage = Stage.load(args.stage) if args.stage else Stage.als130h()
        (controller,) = _controllers(args, stage, many=False).values()
        exported = export(controller, stage, precision=args.precision)
        if args.format == "c":
            text = c_header(exported, args.name)
        else:
            text = json.dumps(exported, indent=2) + "\n"
        if args.out is None:
            sys.stdout.write(text)
        else:
            with atomic_write(args.out) as fh:
                fh.write(text)
            print(f"{exported['c_type']} coefficients written to {args.out}", file=sys.stderr)
    except (_Usage, NiasaError, OSError) as e:
        print(f"niasa export: {e}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
