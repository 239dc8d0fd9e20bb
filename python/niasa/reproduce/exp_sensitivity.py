"""Experiment 11: sensitivities the paper leaves open (noise, delay, derivative corner, Kf)."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from niasa.campaigns import StepPattern, campaign
from niasa.campaigns.censored import format_reduction, format_time
from niasa.control import Pid
from niasa.errors import ParameterError
from niasa.metrics import tolerance_label
from niasa.profiles import PointToPoint, point_to_point
from niasa.reproduce.context import Context
from niasa.reproduce.exp_settling import RECORD
from niasa.reproduce.report import Section, Table
from niasa.stage import Stage

_TOLS = np.array([3e-9, 10e-9, 100e-9])


def _row(
    ctx: Context, label: str, stage: Stage, pid: Pid, move: PointToPoint, base: str
) -> list[str]:
    ctrls = {base: pid, f"{base}+NIASA": ctx.niasa(pid)}
    r = campaign(
        stage,
        ctrls,
        move,
        StepPattern(5, 5, ctx.counts.sensitivity_passes),
        tolerances=_TOLS,
        seed=ctx.seed,
        record=RECORD,
        workers=ctx.workers,
        progress=False,
    )
    s = r.summary()
    red = r.reduction(base, f"{base}+NIASA", resamples=200)
    cells = [label]
    for name in ctrls:
        cells.append(
            " / ".join(
                format_time(
                    s.loc[(name, tolerance_label(t)), "mean"],
                    bound=s.loc[(name, tolerance_label(t)), "lower_bound"],
                )
                for t in _TOLS
            )
        )
    cells.append(
        " / ".join(
            str(int(s.loc[(name, tolerance_label(t)), "unsettled"]))
            for name in ctrls
            for t in _TOLS
        )
    )
    cells.append(
        " / ".join(format_reduction(red.loc[tolerance_label(t)], interval=False) for t in _TOLS)
    )
    ip = [s.loc[(name, tolerance_label(_TOLS[0])), "in_position_noise"] * 1e9 for name in ctrls]
    cells.append(" / ".join(f"{v:.2f}" for v in ip))
    return cells


def _table(title: str, rows: list[list[str]], base: str) -> Table:
    return Table(
        title,
        [
            "setting",
            f"{base} mean [ms] at 3/10/100 nm",
            "+NIASA mean [ms]",
            f"unsettled, {base} then +NIASA, at 3/10/100 nm",
            "reduction [%]",
            "in-position noise [nm]",
        ],
        rows,
    )


def run(ctx: Context) -> Section:
    s = Section("Sensitivities the paper leaves open")
    stage = ctx.stage
    exp1 = point_to_point(5e-3, 1.0)
    exp2 = point_to_point(5e-3, 10.0)
    factory = ctx.factory

    variants: list[tuple[str, Callable[[], list[list[str]]], str]] = []

    def noise_rows() -> list[list[str]]:
        rows = []
        for scale in (0.0, 0.5, 1.0, 2.0):
            st = stage.replace(
                sensor_noise=scale * stage.sensor_noise, force_noise=scale * stage.force_noise
            )
            rows.append(_row(ctx, f"noise × {scale:g}", st, factory, exp1, "PID"))
        return rows

    def delay_rows() -> list[list[str]]:
        rows = []
        for delay in (0, 1, 2):
            st = stage.replace(delay_samples=delay)
            rows.append(
                _row(ctx, f"delay {delay} sample(s), gains of delay 1", st, factory, exp1, "PID")
            )
        return rows

    def corner_rows() -> list[list[str]]:
        rows = []
        default = ctx.high_performance.derivative_cutoff
        assert default is not None  # the high-performance tuning filters its derivative
        for corner in (
            0.5 * default,
            0.75 * default,
            default,
            min(2 * default, 0.45 * stage.sample_rate),
        ):
            try:
                pid = Pid.tune(stage, 315.0, 50.0, 0.01, derivative_cutoff=corner, kaff=stage.mass)
            except ParameterError as e:
                best = str(e).rsplit("best achievable margin:", 1)[-1].strip()
                rows.append(
                    [
                        f"derivative corner {corner:.0f} Hz",
                        f"315 Hz / 50° not reachable (best {best})",
                        "",
                        "",
                        "",
                        "",
                    ]
                )
                continue
            rows.append(
                _row(
                    ctx,
                    f"derivative corner {corner:.0f} Hz (retuned)",
                    stage,
                    pid,
                    exp2,
                    "HP PID+AFF",
                )
            )
        return rows

    def kf_rows() -> list[list[str]]:
        rows = []
        for kf in (5.5, stage.force_constant, 10.0):
            st = stage.replace(force_constant=kf)
            rows.append(_row(ctx, f"force constant {kf:.2f} N/A", st, factory, exp1, "PID"))
        return rows

    variants = [
        ("Sensor and force noise, scaled together (experiment 1 set-up)", noise_rows, "PID"),
        ("Computational delay (experiment 1 set-up)", delay_rows, "PID"),
        (
            "Derivative-filter corner of the high-performance tuning (experiment 2 set-up)",
            corner_rows,
            "HP PID+AFF",
        ),
        (
            "Force constant (experiment 1 set-up; for the loop transmissions see section 3)",
            kf_rows,
            "PID",
        ),
    ]
    for title, fn, base in variants:
        s.tables.append(_table(title, fn(), base))
    s.text = [
        f"Each row is a campaign of {ctx.counts.sensitivity_passes * 10} steps per controller "
        "with one setting changed from the default stage and everything else as in experiments "
        "1 and 2. The settings were not tuned to match the paper; these tables show how far "
        "the unknowns of the real rig move its headline numbers.",
        "The force constant enters only through the amplifier's current limit (the controller "
        "commands force), so it does not change settling unless the move saturates; it does "
        "move where the loop transmission changes regime (section 3). Noise both adds error and "
        "dithers the friction out of its stiff pre-rolling state, which speeds up the PID's creep.",
    ]
    return s
