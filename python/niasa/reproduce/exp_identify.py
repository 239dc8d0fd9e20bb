"""Experiment 4: friction identification — profile (Figs. 6-7), Table 1, settling data (Fig. 9)
and Table 2, with recovery error against the simulated truth."""

from __future__ import annotations

import numpy as np

from niasa.identify import from_settling, identification_run, profile_study, settling_study
from niasa.identify.study import StudyResult
from niasa.profiles import point_to_point
from niasa.reproduce.context import Context
from niasa.reproduce.figures import legend_below, new_figure, save
from niasa.reproduce.report import Comparison, Section, Table
from niasa.simulation import simulate


def _rows(study: StudyResult, key: str) -> tuple[list[list[str]], list[Comparison]]:
    """Table rows per group (paper layout) and comparisons against ``key`` (a format string)."""
    rows, comps = [], []
    for group, d in study.summary().items():
        label = f"{group:g} Hz" if study.kind == "profile" else "step tests"
        for stat in ("mean", "std", "min", "max"):
            rows.append(
                [
                    label,
                    stat,
                    f"{d['sigma'][stat] / 1e6:.2f}",
                    f"{d['fc'][stat]:.2f}",
                    f"{d['true_sigma'][stat] / 1e6:.2f}",
                    f"{d['true_fc'][stat]:.2f}",
                ]
            )
            for p, scale in (("sigma", 1e-6), ("fc", 1.0)):
                comps.append(
                    Comparison(
                        f"{label} {stat} {p}",
                        key.format(g=int(group), stat=stat, p=p),
                        d[p][stat],
                        scale,
                    )
                )
        rows.append(
            [
                label,
                "recovery error median |·|",
                f"{d['sigma_error']['median_abs'] * 100:.1f} %",
                f"{d['fc_error']['median_abs'] * 100:.1f} %",
                "",
                "",
            ]
        )
    return rows, comps


def _pct(summary: dict, p: str) -> str:
    return f"{summary[f'{p}_error']['median_abs'] * 100:.1f} %"


_COLUMNS = ["group", "statistic", "σ [N/µm]", "Fc [N]", "true σ [N/µm]", "true Fc [N]"]


def run(ctx: Context) -> Section:
    s = Section(
        "Friction identification: profile, Table 1, settling data and Table 2 (Figs. 6, 7, 9)"
    )
    pid = ctx.factory
    one = identification_run(ctx.stage, pid, 8.0, seed=ctx.seed)
    fig, ax = new_figure()
    ax.plot(one.trace.t, one.trace.reference * 1e6, "k--", lw=1, label="reference")
    ax.plot(one.trace.t, one.trace.measured * 1e6, lw=0.8, label="measured")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("position [µm]")
    ax.set_title("Fig. 7 — identification profile, 8 Hz decaying sinusoid")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="upper right", fontsize="small")  # the sinusoid has decayed there
    s.figures.append(
        save(fig, ctx, "fig07_identification_profile.png", "Fig. 7 — identification profile (8 Hz)")
    )
    ax = one.fit.plot().axes[0]
    ax.set_title("Fig. 6 — separated friction against displacement, with the Dahl fit")
    legend_below(ax)  # the loops fill the axes
    s.figures.append(
        save(ax.figure, ctx, "fig06_force_displacement.png", "Fig. 6 — force vs displacement, fit")
    )

    n = ctx.counts.identification_runs
    profile = profile_study(
        ctx.stage,
        pid,
        (8.0, 16.0, 32.0),
        n,
        seed=ctx.seed,
        workers=ctx.workers,
        progress=ctx.progress,
    )
    rows1, comps1 = _rows(profile, "table1.{g}hz.{stat}.{p}")
    s.tables.append(
        Table(
            f"Table 1 — identification profile, {n} runs per frequency (truth drawn per run)",
            _COLUMNS,
            rows1,
        )
    )

    # Fig. 9: friction separated from a step's settling.
    move = point_to_point(5e-3, 1.0)
    tr = simulate(ctx.stage, pid, move, move.duration + 0.3, seed=ctx.seed)
    settle = from_settling(tr, ctx.stage)
    fig, ax = new_figure()
    sep = settle.separation
    keep = (tr.t >= settle.start) & (tr.t <= settle.stop)
    ms = (sep.t - settle.start) * 1e3
    ax.plot(ms, sep.motor_force, lw=0.8, label="total force Kf·i")
    ax.plot(ms, sep.friction, lw=0.8, label="frictional component")
    ax.plot((tr.t[keep] - settle.start) * 1e3, tr.friction[keep], "k:", lw=1, label="true friction")
    ax.set_xlabel("time after the move [ms]")
    ax.set_ylabel("force [N]")
    ax.set_title("Fig. 9 — total and frictional force during settling, 5 mm step")
    ax.grid(True, alpha=0.3)
    legend_below(ax, ncol=3)
    s.figures.append(
        save(fig, ctx, "fig09_settling_friction.png", "Fig. 9 — frictional component of settling")
    )

    m = ctx.counts.settling_identifications
    steps = settling_study(
        ctx.stage, pid, m, seed=ctx.seed, workers=ctx.workers, progress=ctx.progress
    )
    rows2, comps2 = _rows(steps, "table2.steps.{stat}.{p}")
    # Table 2's profile column: all frequencies pooled.
    pooled = StudyResult(
        kind="profile",
        group=np.zeros_like(profile.group),
        **{k: getattr(profile, k) for k in ("true_sigma", "true_fc", "sigma", "fc", "rms")},
    )
    rows_p, comps_p = _rows(pooled, "table2.profile.{stat}.{p}")
    for r in rows_p:
        r[0] = "profile (all)"
    for c in comps_p:
        c.quantity = c.quantity.replace("0 Hz", "profile (all)")
    s.tables.append(
        Table(
            f"Table 2 — profile method (pooled) and step tests ({m} steps)",
            _COLUMNS,
            rows_p + rows2,
        )
    )
    s.comparisons = comps1 + comps_p + comps2
    sum_p, sum_s = pooled.summary()[0.0], steps.summary()
    sg = next(iter(sum_s.values()))
    s.text = [
        "Each run draws its true friction from the campaign distribution (Table 2's spread), "
        "runs the identification on the measured (quantised, noisy) position and the motor "
        "current like a real drive, and compares the estimate with the truth — which the paper "
        "could not do. The paper's table columns are statistics of its estimates over its rig's "
        "positions; ours are statistics of estimates over drawn truths, so means and spreads "
        "follow the drawn distribution when identification is accurate.",
        f"Recovery: the profile method's median error is {_pct(sum_p, 'sigma')} on σ and "
        f"{_pct(sum_p, 'fc')} on Fc; from settling data it is {_pct(sg, 'sigma')} and "
        f"{_pct(sg, 'fc')}. "
        "Settling identification is biased low on σ: the stage dithers by fractions of a "
        "nanometre during settling, the size of the sensor noise, so the measured path cannot "
        "show which micro-reversals are real. The paper found both methods 'very similar'.",
    ]
    s.results = {
        "profile_summary": {str(k): v for k, v in profile.summary().items()},
        "settling_summary": {str(k): v for k, v in steps.summary().items()},
        "example_fit": one.fit.to_dict(),
    }
    return s
