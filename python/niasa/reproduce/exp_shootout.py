"""Section 13: the shoot-out — NIASA against the other friction compensators, paired, on
three plants, at each compensator's documented default rule."""

from __future__ import annotations

from typing import Any

import numpy as np

from niasa.campaigns import ShootoutResult, StepPattern, shootout
from niasa.campaigns.censored import format_reduction, format_time
from niasa.compensators import defaults
from niasa.control import Controller, Pid
from niasa.metrics import tolerance_label
from niasa.reproduce.context import Context
from niasa.reproduce.exp_plants import matched_models
from niasa.reproduce.exp_settling import RECORD, setup_exp1, setup_exp2
from niasa.reproduce.figures import save
from niasa.reproduce.report import Figure, Section, Table

__all__ = ["compensators", "run"]

SHOWN = (3e-9, 10e-9, 100e-9)
"""Tolerances of the section's tables [m]."""


def compensators(ctx: Context, pid: Pid) -> dict[str, Controller]:
    """Every compensator at its default rule around base ``pid``
    (:func:`niasa.compensators.defaults`): the models they carry are the default stage's Dahl
    (what identification gives), the crossover the base PID's on the discrete friction-free
    loop."""
    return defaults(ctx.stage, pid)


def _run(ctx: Context, key: str) -> ShootoutResult:
    if key not in ctx.shootouts:
        setup = setup_exp1(ctx) if key == "exp1" else setup_exp2(ctx)
        ctx.shootouts[key] = shootout(
            ctx.stage,
            compensators(ctx, setup.pid),
            setup.move,
            matched_models(ctx.stage),
            StepPattern(5, 5, ctx.counts.shootout_passes),
            seed=ctx.seed,
            record=RECORD,
            workers=ctx.workers,
            progress=ctx.progress,
        )
    return ctx.shootouts[key]


def run(ctx: Context) -> Section:
    s = Section("Shoot-out: NIASA against the other friction compensators")
    exps = {
        "exp1": "experiment 1 (factory PID, 5 mm at 1 m/s²)",
        "exp2": "experiment 2 (high-performance PID + AFF, 5 mm at 10 m/s²)",
    }
    verdict_data: dict[str, dict[tuple[str, str], dict[str, Any]]] = {}
    results = {}
    for key, label in exps.items():
        res = _run(ctx, key)
        table = res.table()
        red = res.reduction("PID", resamples=500)
        rows = []
        for plant in res.plants:
            pid_ip = table.loc[(plant, "PID", tolerance_label(SHOWN[0])), "in_position_noise"]
            for comp in res.compensators:
                cells = [plant, comp]
                for tol in SHOWN:
                    t = table.loc[(plant, comp, tolerance_label(tol))]
                    cells.append(
                        f"{format_time(t['mean'], bound=t['lower_bound'])} / "
                        f"{format_time(t['p95'])} / {int(t['unsettled'])}"
                    )
                ip = table.loc[(plant, comp, tolerance_label(SHOWN[0])), "in_position_noise"]
                cells.append(f"{ip * 1e9:.2f}" if np.isfinite(ip) else "n/a")
                for tol in SHOWN:
                    if comp == "PID":
                        cells.append("—")
                        continue
                    r = red.loc[(plant, comp, tolerance_label(tol))]
                    cells.append(format_reduction(r))
                    case = verdict_data.setdefault(comp, {}).setdefault((key, plant), {})
                    case[{SHOWN[0]: "r3", SHOWN[1]: "r10", SHOWN[2]: "r100"}[tol]] = r
                    case["noise"] = float(ip / pid_ip) if pid_ip > 0 else float("nan")
                rows.append(cells)
        s.tables.append(
            Table(
                f"{label}: mean / p95 settling time [ms] / unsettled steps (of "
                f"{ctx.counts.shootout_passes * 10}) at ±3, ±10, ±100 nm — an unsettled step "
                f"counts at the {RECORD:g} s record, so ≥ marks a mean that is a lower bound, "
                "p95 is Kaplan–Meier (> record: not reached) —, in-position noise [nm rms], and "
                "the reduction of the mean against PID [%] over all steps with paired 95 % "
                "bootstrap intervals (≤: at most, the compensator has unsettled steps; ≥: at "
                "least, the PID has; ~: both)",
                [
                    "plant",
                    "compensator",
                    "±3 nm: mean / p95 / unsettled",
                    "±10 nm: mean / p95 / unsettled",
                    "±100 nm: mean / p95 / unsettled",
                    "in-position noise",
                    "red. ±3 nm",
                    "red. ±10 nm",
                    "red. ±100 nm",
                ],
                rows,
            )
        )
        s.figures.append(_figure(ctx, res, key, label))
        results[key] = {
            "table": table.reset_index().to_dict(orient="list"),
            "reduction": red.reset_index().to_dict(orient="list"),
        }
    s.text = [
        "Every compensator wraps the same base PID (the factory tuning for experiment 1, the "
        "high-performance tuning with acceleration feedforward for experiment 2) and runs on "
        "the same paired steps, friction draws and noise on each plant (`niasa.shootout`). The "
        "comparison is at each method's documented default rule (`niasa.compensators."
        "defaults`), each given the model information NIASA gets (the σ̂, fĉ of "
        "`Niasa.for_stage`): friction feedforward with that Dahl model driven by the "
        "measurement; a disturbance observer with the PID's integral dropped (PD + DOB) and "
        "two proper Q stages at 0.5 × the crossover; a reset integrator that resets once per "
        "move inside the pre-rolling length fc/σ; a variable-gain integral at the largest gain "
        "(at most 1 + σ̂/kP, NIASA's peak) that keeps 30° of phase margin on the sliding loop; "
        "dither that moves the free mass 0.25 fc/σ at 1 kHz and fades out over 10 ms; a "
        "nonlinear PID whose integral gain rises to NIASA's peak inside fc/σ; a HIGS integrator "
        "inside fc/σ; and a Maxwell-slip friction observer of NIASA's model with gain 1/τ_d — "
        "not at each method's best: tuning them all with one budget is later work (the "
        "fair-tuning issue).",
        f"{ctx.counts.shootout_passes * 10} steps per compensator and plant, {RECORD:g} s of "
        "record. The verdicts below are read off the tables.",
        *_verdicts(verdict_data),
    ]
    s.results = results
    return s


def _verdicts(data: dict[str, dict[tuple[str, str], dict[str, Any]]]) -> list[str]:
    """One measured line per compensator: where it wins and loses most at ±3 nm, its range at
    ±100 nm, and its in-position noise against the PID's; a reduction that is a bound (one
    arm has unsettled steps) is printed as one."""
    names = {"exp1": "experiment 1", "exp2": "experiment 2"}
    lines = []
    for comp, cases in data.items():
        r3 = {k: v["r3"] for k, v in cases.items() if np.isfinite(v["r3"]["reduction"])}
        r100 = [v["r100"] for v in cases.values() if np.isfinite(v["r100"]["reduction"])]
        noise = [v["noise"] for v in cases.values() if np.isfinite(v["noise"])]
        if not r3:
            continue
        best = max(r3, key=lambda k: r3[k]["reduction"])
        worst = min(r3, key=lambda k: r3[k]["reduction"])

        def pct(r: Any) -> str:
            return format_reduction(r, interval=False) + " %"

        text = (
            f"**{comp}**: at ±3 nm it cuts the PID's mean most on {best[1]} in {names[best[0]]} "
            f"({pct(r3[best])}) and least on {worst[1]} in {names[worst[0]]} "
            f"({pct(r3[worst])})"
        )
        if r100:
            lo = min(r100, key=lambda r: r["reduction"])
            hi = max(r100, key=lambda r: r["reduction"])
            text += f"; at ±100 nm {pct(lo)} … {pct(hi)}"
        unsettled = sum(int(v["r3"]["not_settled_other"]) for v in cases.values())
        steps = sum(int(v["r3"]["n"]) for v in cases.values())
        if unsettled:
            text += f"; {unsettled} of {steps} steps unsettled at ±3 nm"
        if noise:
            text += f"; in-position noise {min(noise):.2f} … {max(noise):.2f} × the PID's"
        lines.append(text + ".")
    return lines


def _figure(ctx: Context, res: ShootoutResult, key: str, label: str) -> Figure:
    fig = res.plot(title=f"Shoot-out, {label}")
    return save(fig, ctx, f"fig_shootout_{key}.png", f"Shoot-out, {label}: mean and 5–95 % band")
