"""Experiments 5, 6 and 8: step campaigns with and without NIASA (Figs. 10-13, 15-20)."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from niasa.campaigns import CampaignResult, StepPattern, campaign
from niasa.campaigns.censored import format_reduction, format_time
from niasa.control import Controller, Pid
from niasa.metrics import DEFAULT_TOLERANCES, tolerance_label
from niasa.profiles import PointToPoint, point_to_point
from niasa.reproduce.context import Context
from niasa.reproduce.evidence import (
    ExampleTrace,
    StepEvidence,
    pick_steps,
    resimulate_steps,
    step_evidence,
)
from niasa.reproduce.figures import legend_below, new_figure, save
from niasa.reproduce.report import Comparison, Figure, Section, Table
from niasa.simulation import simulate
from niasa.stage import Stage
from niasa.trace import Trace

if TYPE_CHECKING:
    import pandas as pd

RECORD = 3.0
"""Record after each move [s]: long enough for the factory PID's slow pre-rolling tail to reach
±3 nm in (almost) every step, so that the means are not censored. The paper does not state its
record length."""


@dataclass(frozen=True)
class Setup:
    """One step experiment: a base PID, its move, and how many passes."""

    label: str
    base: str
    pid: Pid
    move: PointToPoint
    passes: int
    tolerances: tuple[float, ...] = DEFAULT_TOLERANCES
    stage: Stage | None = None
    """The plant, if not the context's default stage (e.g. another friction model)."""


def run_campaign(ctx: Context, setup: Setup, key: str) -> CampaignResult:
    """The campaign of ``setup`` (kept in ``ctx.campaigns`` under ``key``)."""
    if key not in ctx.campaigns:
        ctrls: dict[str, Controller] = {
            setup.base: setup.pid,
            f"{setup.base}+NIASA": ctx.niasa(setup.pid),
        }
        ctx.campaigns[key] = campaign(
            setup.stage or ctx.stage,
            ctrls,
            setup.move,
            StepPattern(5, 5, setup.passes),
            tolerances=setup.tolerances,
            seed=ctx.seed,
            record=RECORD,
            workers=ctx.workers,
            progress=ctx.progress,
        )
    return ctx.campaigns[key]


def reduction_table(result: CampaignResult, base: str) -> tuple[Table, pd.DataFrame]:
    """Per-tolerance restricted means (unsettled steps counted at the record), stds, unsettled
    counts and paired reductions with bootstrap intervals and the Wilcoxon p-value."""
    other = f"{base}+NIASA"
    s = result.summary()
    red = result.reduction(base, other)
    rows = []
    for tol in result.tolerances:
        lab = tolerance_label(tol)
        a, b, r = s.loc[(base, lab)], s.loc[(other, lab)], red.loc[lab]
        rows.append(
            [
                f"±{tol * 1e9:g} nm",
                f"{format_time(a['mean'], bound=a['lower_bound'], digits=1)} ± "
                f"{a['std'] * 1e3:.1f}",
                f"{format_time(b['mean'], bound=b['lower_bound'], digits=1)} ± "
                f"{b['std'] * 1e3:.1f}",
                f"{int(a['unsettled'])} / {int(b['unsettled'])}",
                format_reduction(r, digits=1),
                _p_value(r["p_value"]),
            ]
        )
    table = Table(
        f"Mean settling time ± 1 std [ms] (restricted: an unsettled step counts at the "
        f"{result.record:g} s record, ≥ marks a lower bound), reduction of the mean [%] with its "
        "paired 95 % bootstrap interval (≤/≥: a bound, as one arm has unsettled steps) and the "
        "Wilcoxon signed-rank p-value",
        ["tolerance", base, other, "unsettled (base / NIASA)", "reduction", "p"],
        rows,
    )
    return table, red


def unsettled_cell(red: Any) -> str:
    """The unsettled steps of a reduction table (by tolerance) where there are any, as
    ``"±3: 2/0; ±5: 1/0"`` (base / other), or ``"none"``."""
    parts = [
        f"±{t[:-2]}: {int(r['not_settled_base'])}/{int(r['not_settled_other'])}"
        for t, r in red.iterrows()
        if r["not_settled_base"] or r["not_settled_other"]
    ]
    return "; ".join(parts) or "none"


def _p_value(p: float) -> str:
    if not np.isfinite(p):
        return "n/a"
    return "< 0.001" if p < 1e-3 else f"{p:.3f}"


def example_traces(
    ctx: Context,
    setup: Setup,
    result: CampaignResult,
    controller: Controller,
    count: int | None = None,
    record: float = 1.0,
) -> list[ExampleTrace]:
    """``count`` steps (default ``ctx.counts.example_traces``) re-simulated with their drawn
    friction (:func:`niasa.reproduce.evidence.resimulate_steps`), each after one step back,
    recorded in full for ``record`` [s] after the move (the campaign itself keeps only
    metrics). The same steps for every controller."""
    stage = setup.stage or ctx.stage
    models = pick_steps(ctx, stage, result, setup.base, count or ctx.counts.example_traces, 11)
    return resimulate_steps(ctx, stage, setup.move, models, controller, record)


BANDS = (3e-9, 10e-9)
"""Tolerance bands shaded and labelled on the trace figures [m]: the paper's tightest and the
one its Table 3 and section 10 discuss."""


def tolerance_bands(
    ax: Any, bands: tuple[float, ...] = BANDS, scale: float = 1e-9, center: float = 0.0
) -> None:
    """Shade ``center ± band`` for each of ``bands`` [m] (on an axis in units of ``scale``
    [m], ``center`` in those units), the narrower darker, each labelled just outside the right
    edge of the axes: the widest above its upper edge, the others below their lower edges, so
    that labels never overlap."""
    from matplotlib.transforms import blended_transform_factory

    edge = blended_transform_factory(ax.transAxes, ax.transData)
    for k, band in enumerate(sorted(bands, reverse=True)):
        b = band / scale
        ax.axhspan(center - b, center + b, color=str(0.9 - 0.1 * k), zorder=0, lw=0)
        ax.text(
            1.01,
            center + b if k == 0 else center - b,
            f"±{b:g} nm",
            transform=edge,
            va="bottom" if k == 0 else "top",
            ha="left",
            fontsize=7,
            color="0.3",
            clip_on=False,
        )


def _step_label(k: int, tr: Trace) -> str:
    drawn = getattr(tr, "drawn", None)
    if drawn is None:
        return f"step {k + 1}"
    return f"step {k + 1}: σ = {drawn.sigma / 1e6:.2f} N/µm, Fc = {drawn.fc:.3f} N"


def plot_traces(
    ctx: Context,
    traces: Sequence[Trace],
    name: str,
    title: str,
    tau: float | None = None,
    span: float = 0.6,
    limit: float = 300.0,
    *,
    bands: tuple[float, ...] = BANDS,
) -> Figure:
    """Position error after the move for ``span`` [s], ±``limit`` [nm]; with ``tau`` [s], the
    ideal first-order decay from the first trace's largest excursion after its first zero
    crossing (the start of its final approach). ``bands`` [m] are shaded and labelled; each
    step's label gives the friction drawn for it (traces from :func:`example_traces`). The
    legend sits below the axes."""
    fig = trace_figure(traces, title, tau, span, limit, bands=bands)
    return save(fig, ctx, name, title)


def trace_figure(
    traces: Sequence[Trace],
    title: str,
    tau: float | None = None,
    span: float = 0.6,
    limit: float = 300.0,
    *,
    bands: tuple[float, ...] = BANDS,
) -> Any:
    """The figure of :func:`plot_traces`, not saved."""
    fig, ax = new_figure(figsize=(6.4, 4.8))
    for k, tr in enumerate(traces):
        keep = tr.t >= tr.move_end
        ax.plot(tr.t[keep] - tr.move_end, tr.error[keep] * 1e9, lw=0.8, label=_step_label(k, tr))
    if tau is not None and traces:
        tr = traces[0]
        after = np.flatnonzero(tr.t >= tr.move_end)
        e = tr.error[after]
        cross = np.flatnonzero(np.sign(e) != np.sign(e[0]))
        if cross.size:
            k0 = after[cross[0] + int(np.argmax(np.abs(e[cross[0] :])))]
            tt = tr.t[k0:] - tr.t[k0]
            ideal = tr.error[k0] * np.exp(-tt / tau)
            ax.plot(
                tt + tr.t[k0] - tr.move_end,
                ideal * 1e9,
                "k--",
                lw=1.2,
                label=f"first order, τ = {tau} s",
            )
    ax.set_xlim(0, span)
    ax.set_ylim(-limit, limit)
    tolerance_bands(ax, bands)
    if traces and bands and max(bands) * 1e9 < 0.05 * limit:
        _zoom_on_bands(ax, traces, bands, span)
    ax.set_xlabel("time after the move [s]")
    ax.set_ylabel("position error [nm]")
    ax.set_title(title)
    ax.grid(True, alpha=0.3)
    legend_below(ax)
    return fig


def _zoom_on_bands(ax: Any, traces: Sequence[Trace], bands: tuple[float, ...], span: float) -> None:
    """An inset in the (settled, so free) upper right of ``ax``: ±2.5 × the widest band over
    the time after every trace has entered it, y ticked at the bands."""
    wide = 2.5 * max(bands) * 1e9
    start = 0.0
    for tr in traces:
        after = tr.t >= tr.move_end
        t, e = tr.t[after] - tr.move_end, np.abs(tr.error[after]) * 1e9
        out = np.flatnonzero((e > wide) & (t <= span))
        if out.size:
            start = max(start, float(t[min(out[-1] + 1, t.size - 1)]))
    start = min(start, 0.8 * span)
    inset = ax.inset_axes((0.45, 0.55, 0.53, 0.4))
    for tr, line in zip(traces, ax.get_lines(), strict=False):
        keep = (tr.t >= tr.move_end + start) & (tr.t <= tr.move_end + span)
        inset.plot(tr.t[keep] - tr.move_end, tr.error[keep] * 1e9, lw=0.6, color=line.get_color())
    for k, band in enumerate(sorted(bands, reverse=True)):
        inset.axhspan(-band * 1e9, band * 1e9, color=str(0.9 - 0.1 * k), zorder=0, lw=0)
    ticks = sorted({*(b * 1e9 for b in bands), *(-b * 1e9 for b in bands)})
    inset.set_yticks(ticks, labels=[f"{v:+g}" for v in ticks])
    inset.set_xlim(start, span)
    inset.set_ylim(-wide, wide)
    inset.tick_params(labelsize=7)
    inset.set_title("zoom on the tolerance bands [nm]", fontsize=7)
    inset.grid(True, alpha=0.3)


def plot_campaign(ctx: Context, result: CampaignResult, name: str, title: str) -> Figure:
    fig, ax = new_figure(figsize=(7.6, 4.2))
    result.plot(ax=ax, title=title)
    return save(fig, ctx, name, title)


def move_comparisons(move: PointToPoint, key: str) -> list[Comparison]:
    return [
        Comparison("move duration", f"{key}.move_duration", move.duration, 1e3, "profile"),
        Comparison(
            "peak velocity",
            f"{key}.peak_velocity",
            move.peak_velocity,
            1e3 if key.startswith("exp") else 1e6,
            "profile",
        ),
    ]


def evidence(ctx: Context, setup: Setup, key: str, name: str, pid: Controller) -> StepEvidence:
    """The measured evidence (:mod:`niasa.reproduce.evidence`) for controller ``name`` of the
    campaign ``key`` (cached)."""
    if (key, name) not in ctx.evidence:
        count = 20 if ctx.quick else 60
        result = run_campaign(ctx, setup, key)
        ctx.evidence[key, name] = step_evidence(
            ctx, setup.stage or ctx.stage, setup.move, result, name, pid, count, record=RECORD
        )
    return ctx.evidence[key, name]


def _pct(x: float) -> str:
    return "n/a" if not np.isfinite(x) else f"{100 * x:.0f} %"


def reduction_note(
    tol: float,
    base: str,
    ev_base: StepEvidence,
    ev_niasa: StepEvidence,
    law_tau: float,
    red: Any,
) -> str:
    """What the measured evidence says at tolerance ``tol`` [m] (one line for a headline row),
    with the reduction's row ``red`` (its means, unsettled steps, bound and p-value)."""
    inside = (ev_base.inside_at_end[tol], ev_niasa.inside_at_end[tol])
    pre = ev_base.prerolling_at_settling[tol]
    parts = [
        f"at ±{tol * 1e9:g} nm: means {red['mean_base'] * 1e3:.2f} / "
        f"{red['mean_other'] * 1e3:.2f} ms, unsettled {int(red['not_settled_base'])} / "
        f"{int(red['not_settled_other'])}, Wilcoxon p {_p_value(red['p_value'])}"
        + ("" if red["bound"] == "exact" else f", the reduction is a bound ({red['bound']})")
    ]
    if max(inside) > 0.05:
        parts.append(
            f"{_pct(inside[0])} of {base} and {_pct(inside[1])} of NIASA steps are already inside "
            f"when the profile ends (mean |e| there {ev_base.end_error_abs * 1e9:.0f} nm)"
        )
    if np.isfinite(pre):
        regime = "in pre-rolling" if pre >= 0.5 else "still sliding"
        parts.append(
            f"{base} settles into the band {regime} in {_pct(pre if pre >= 0.5 else 1 - pre)} "
            f"of steps (pre-rolling creep law (σ+kP)/kI = {law_tau:.2f} s)"
        )
    return "; ".join(parts)


def _step_section(
    ctx: Context, title: str, setup: Setup, key: str, figs: dict[str, str]
) -> Section:
    result = run_campaign(ctx, setup, key)
    table, red = reduction_table(result, setup.base)
    reductions = red["reduction"].to_numpy()
    s = Section(title)
    fig_campaign = plot_campaign(ctx, result, figs["campaign"], figs["campaign_title"])
    s.figures.append(fig_campaign)
    s.tables.append(table)
    other = f"{setup.base}+NIASA"
    ev_base = evidence(ctx, setup, key, setup.base, setup.pid)
    ev_niasa = evidence(ctx, setup, key, other, ctx.niasa(setup.pid))
    law_tau = (ctx.dahl.sigma + setup.pid.kp) / setup.pid.ki
    tols = result.tolerances
    lo, hi = int(np.nanargmin(reductions)), int(np.nanargmax(reductions))
    s.comparisons = [
        *move_comparisons(setup.move, key),
        *(
            Comparison(
                f"{word} reduction over the tolerances",
                f"{key}.reduction_{end}",
                reductions[i],
                note=reduction_note(
                    float(tols[i]), setup.base, ev_base, ev_niasa, law_tau, red.iloc[i]
                ),
                headline=True,
                tolerance=float(tols[i]),
            )
            for word, end, i in (("smallest", "min", lo), ("largest", "max", hi))
        ),
    ]
    s.tables.append(evidence_table(result.tolerances, setup.base, ev_base, ev_niasa))
    summary = result.summary()
    s.results = {
        "steps_per_controller": int(len(result.steps) // 2),
        "record_s": RECORD,
        "summary": summary.reset_index().to_dict(orient="list"),
        "reduction_percent": dict(
            zip(result.tolerances.tolist(), reductions.tolist(), strict=True)
        ),
        "evidence": {setup.base: ev_base.__dict__, other: ev_niasa.__dict__},
    }
    return s


def evidence_table(
    tolerances: np.ndarray, base: str, ev_base: StepEvidence, ev_niasa: StepEvidence
) -> Table:
    """The measured evidence per tolerance, for both controllers."""
    rows = [
        [
            f"±{t * 1e9:g} nm",
            f"{_pct(ev_base.inside_at_end[t])} / {_pct(ev_niasa.inside_at_end[t])}",
            f"{_pct(ev_base.prerolling_at_settling[t])} / "
            f"{_pct(ev_niasa.prerolling_at_settling[t])}",
        ]
        for t in map(float, tolerances)
    ]
    return Table(
        f"Measured evidence ({ev_base.steps} re-simulated steps per controller with their drawn "
        f"friction): share of steps inside the band when the profile ends (campaign), and share "
        f"settling into the band with the friction in pre-rolling (velocity reversals or "
        f"σ′ ≥ 0.2 σ over the last 5 ms), {base} / +NIASA. Mean error at the end of the profile "
        f"{ev_base.end_error * 1e9:+.1f} nm / {ev_niasa.end_error * 1e9:+.1f} nm (mean |e| "
        f"{ev_base.end_error_abs * 1e9:.1f} / {ev_niasa.end_error_abs * 1e9:.1f} nm); final "
        f"approaches (±100 → ±3 nm) in pre-rolling {_pct(ev_base.tail_prerolling)} / "
        f"{_pct(ev_niasa.tail_prerolling)}",
        ["tolerance", "inside at profile end", "pre-rolling when settling"],
        rows,
    )


def setup_exp1(ctx: Context) -> Setup:
    """The first experiment: factory PID, 5 mm at 1 m/s², 25 passes (250 steps)."""
    return Setup("exp1", "PID", ctx.factory, point_to_point(5e-3, 1.0), ctx.counts.exp1_passes)


def setup_exp2(ctx: Context) -> Setup:
    """The second experiment: high-performance PID + AFF, 5 mm at 10 m/s², 50 passes."""
    return Setup(
        "exp2",
        "HP PID+AFF",
        ctx.high_performance,
        point_to_point(5e-3, 10.0),
        ctx.counts.exp2_passes,
    )


def experiment_1(ctx: Context) -> Section:
    """Factory PID vs PID+NIASA, 5 mm at 1 m/s² (Figs. 10-13)."""
    setup = setup_exp1(ctx)
    s = _step_section(
        ctx,
        "Experiment 1: factory PID vs PID+NIASA, 5 mm at 1 m/s² (Figs. 10–13)",
        setup,
        "exp1",
        {
            "campaign": "fig10_exp1_settling.png",
            "campaign_title": "Fig. 10 — 5 mm steps, factory PID",
        },
    )
    pid_traces = example_traces(ctx, setup, ctx.campaigns["exp1"], setup.pid, record=2.0)
    niasa_traces = example_traces(ctx, setup, ctx.campaigns["exp1"], ctx.niasa(setup.pid))
    s.figures += [
        plot_traces(
            ctx,
            pid_traces,
            "fig11_pid_traces.png",
            "Fig. 11 — settling under PID alone",
            span=2.0,
            limit=150.0,
        ),
        plot_traces(
            ctx,
            niasa_traces[:1],
            "fig12_niasa_vs_first_order.png",
            "Fig. 12 — PID+NIASA against the ideal first-order decay",
            tau=0.01,
            span=0.2,
            limit=100.0,
        ),
        plot_traces(
            ctx, niasa_traces, "fig13_niasa_traces.png", "Fig. 13 — settling under PID+NIASA"
        ),
    ]
    n = int(len(ctx.campaigns["exp1"].steps) // 2)
    ev = evidence(ctx, setup, "exp1", setup.base, setup.pid)
    sigma = ctx.dahl.sigma
    law_pid = (sigma + setup.pid.kp) / setup.pid.ki
    law_niasa = 0.01 * (sigma + setup.pid.kp) / (setup.pid.kp + 4e6)
    pre = list(ev.prerolling_at_settling.values())  # by tolerance, 3 … 100 nm
    s.text = [
        f"{n} steps per controller (passes of 5 steps up and 5 back over 25 mm, friction drawn per "
        f"step from Table 2's spread, paired noise), {RECORD:g} s of record after each move. "
        "Figs. 11–13 re-simulate three of the drawn steps in full, each after one step back.",
        f"The PID's tail is the pre-rolling creep the paper describes: "
        f"{_pct(pre[0])} of its steps settle into ±3 nm with the friction "
        "in pre-rolling (the evidence table), where the loop is a stiff spring and the "
        f"integrator closes the error with τ = (σ + kP)/kI = {law_pid:.2f} s at the nominal σ; "
        f"NIASA's law gives τ_d(σ + kP)/(kP + σ̂) = {law_niasa * 1e3:.0f} ms (section 10 checks "
        "both on pre-rolling tails). At ±100 nm the PID settles with the friction still sliding "
        f"in {_pct(1 - pre[-1])} of steps, where NIASA's model slope is "
        "near zero too, so the reduction there is the smallest.",
    ]
    return s


CORNER_FACTORS = (0.5, 0.75, 1.0, 2.0)
"""Plausible derivative-filter corners of the high-performance tuning, as multiples of the
default (the paper gives none); capped at 0.45 of the sample rate."""


def corner_range(ctx: Context) -> dict[str, Any]:
    """Experiment 2 retuned (315 Hz, 50°) at each plausible derivative corner: the corners that
    reach the target, those that do not, and the reduction per tolerance at each (cached)."""
    if ctx.corners is not None:
        return ctx.corners
    from niasa.errors import ParameterError

    setup = setup_exp2(ctx)
    default = float(setup.pid.derivative_cutoff or 0.0)
    reached: dict[float, list[float]] = {}
    missed: list[float] = []
    for factor in CORNER_FACTORS:
        corner = min(factor * default, 0.45 * ctx.stage.sample_rate)
        try:
            pid = Pid.tune(
                ctx.stage,
                315.0,
                50.0,
                0.01,
                derivative_cutoff=corner,
                kvff=setup.pid.kvff,
                kaff=setup.pid.kaff,
            )
        except ParameterError:
            missed.append(corner)
            continue
        variant = Setup(setup.label, setup.base, pid, setup.move, setup.passes)
        res = run_campaign(ctx, variant, f"exp2.corner.{corner:.0f}")
        reached[corner] = res.reduction(setup.base, f"{setup.base}+NIASA")["reduction"].tolist()
    out = {"default": default, "reductions": reached, "unreachable": missed}
    ctx.corners = out
    return out


def experiment_2(ctx: Context) -> Section:
    """High-performance PID + acceleration feedforward vs + NIASA, 5 mm at 10 m/s² (Fig. 15)."""
    setup = setup_exp2(ctx)
    s = _step_section(
        ctx,
        "Experiment 2: high-performance PID + acceleration feedforward vs + NIASA, "
        "5 mm at 10 m/s² (Fig. 15)",
        setup,
        "exp2",
        {
            "campaign": "fig15_exp2_settling.png",
            "campaign_title": "Fig. 15 — 5 mm steps, high-performance PID + AFF",
        },
    )
    result = ctx.campaigns["exp2"]
    n = int(len(result.steps) // 2)
    ev = evidence(ctx, setup, "exp2", setup.base, setup.pid)
    late_pid = setup.pid.replace(feedforward_timing="sampled")
    late = step_evidence(
        ctx, ctx.stage, setup.move, result, setup.base, late_pid, ev.steps, record=0.05
    )
    corners = corner_range(ctx)
    tols = result.tolerances
    names = ", ".join(f"{c:.0f}" for c in corners["reductions"])
    for c in s.comparisons:
        if c.key in ("exp2.reduction_min", "exp2.reduction_max") and c.tolerance is not None:
            j = int(np.argmin(np.abs(tols - c.tolerance)))
            at = [r[j] for r in corners["reductions"].values()]
            c.note += (
                f"; retuned at derivative corners {names} Hz: {np.nanmin(at):.0f}–"
                f"{np.nanmax(at):.0f} % at this tolerance"
            )
    sampled = Setup(setup.label, setup.base, late_pid, setup.move, setup.passes)
    red_late = run_campaign(ctx, sampled, "exp2.sampled").reduction(
        setup.base, f"{setup.base}+NIASA"
    )
    summary = result.summary()
    t100 = float(tols[-1])
    m100 = [
        summary.loc[(name, tolerance_label(t100)), "mean"] * 1e3
        for name in (setup.base, f"{setup.base}+NIASA")
    ]
    late_at = ", ".join(
        f"{format_reduction(red_late.loc[tolerance_label(t)], interval=False)} % at ±{t * 1e9:g} nm"
        for t in tols[3:]
    )
    s.text = [
        f"{n} steps per controller (500 in the paper), {RECORD:g} s of record after each move. "
        f"The acceleration feedforward is the moving mass ({ctx.stage.mass:g} kg) applied for the "
        'hold interval in which each command acts (`Pid(feedforward_timing="interval")`): '
        f"the profile ends {ev.end_error_abs * 1e9:.0f} nm from the target on average (mean "
        f"signed error {ev.end_error * 1e9:+.0f} nm over {ev.steps} re-simulated steps). With "
        "niasa 0.1's sampled feedforward (`kaff·a_ref(kT)` through the one-sample delay, acting "
        f"late) the same steps end {late.end_error_abs * 1e9:.0f} nm off "
        f"({late.end_error * 1e9:+.0f} nm), and the reductions are {late_at}.",
        f"At ±100 nm {_pct(ev.inside_at_end[t100])} of the PID's steps are already inside the "
        f"band when the profile ends: the reduction there compares means of {m100[0]:.2f} ms "
        f"and {m100[1]:.2f} ms (one sample is {ctx.stage.period * 1e3:.3f} ms). "
        "At ±3 … ±50 nm the PID's remaining error closes in pre-rolling (the evidence table), "
        "where NIASA's extra integral gain acts.",
        "The paper does not give the derivative-filter corner of its high-performance tuning. "
        "niasa's rule (`Pid.tune`): min(5 × crossover, sample rate / 4) = "
        f"{corners['default']:.0f} Hz; the headline notes carry the range over other plausible "
        "corners.",
    ]
    s.results["corners"] = corners
    s.results["sampled_feedforward"] = {
        "end_error_m": [late.end_error, late.end_error_abs],
        "reduction_percent": dict(zip(tols.tolist(), red_late["reduction"].tolist(), strict=True)),
    }
    return s


def experiment_small(ctx: Context) -> Section:
    """5 µm at 0.1 m/s² and 50 nm at 1 mm/s², both PIDs with and without NIASA (Figs. 16-20)."""
    passes = ctx.counts.small_passes
    s = Section("Small steps: 5 µm and 50 nm (Figs. 16–20)")
    tol_5um = np.array([3, 5, 10, 20, 50]) * 1e-9
    tol_50nm = np.array([3, 5, 10, 20]) * 1e-9
    rows = []
    reductions = {}
    sliding = {}
    for size, move, tols, key in (
        ("5 µm", point_to_point(5e-6, 0.1), tol_5um, "small.5um"),
        ("50 nm", point_to_point(50e-9, 1e-3), tol_50nm, "small.50nm"),
    ):
        s.comparisons += move_comparisons(move, key)
        for base, pid, fig in (
            ("PID", ctx.factory, "16"),
            ("HP PID+AFF", ctx.high_performance, "17"),
        ):
            setup = Setup(key, base, pid, move, passes, tols)
            result = run_campaign(ctx, setup, f"{key}.{base}")
            table, frame = reduction_table(result, base)
            table.title = f"{size} steps, {base}: " + table.title
            s.tables.append(table)
            red = frame["reduction"].to_numpy()
            reductions[f"{size} {base}"] = red.tolist()
            unsettled = unsettled_cell(frame)
            ev = evidence(ctx, setup, f"{key}.{base}", base, pid)
            sliding[(size, base)] = ev.sliding
            rows.append(
                [
                    size,
                    base,
                    f"{np.nanmin(red):.1f}",
                    f"{np.nanmax(red):.1f}",
                    unsettled,
                    _pct(ev.sliding),
                    f"{ev.end_error_abs * 1e9:.1f}",
                ]
            )
            if size == "5 µm":
                s.figures.append(
                    plot_campaign(
                        ctx,
                        result,
                        f"fig{fig}_5um_{'pid' if base == 'PID' else 'hp'}.png",
                        f"Fig. {fig} — 5 µm steps, {base}",
                    )
                )
    s.tables.insert(
        0,
        Table(
            "Reduction of the mean settling time [%] (restricted means, the tables below), the "
            "unsettled steps (base / NIASA, by tolerance), the share of the base PID's steps "
            "whose friction reaches 95 % of fc (sliding), and its mean |error| at the end of "
            "the profile [nm] (re-simulated steps)",
            [
                "step",
                "base PID",
                "smallest",
                "largest",
                "unsettled (base / NIASA)",
                "sliding",
                "|e| at profile end",
            ],
            rows,
        ),
    )
    # Figs. 18-20: typical 50 nm steps.
    move = point_to_point(50e-9, 1e-3)
    for fig, label, ctrl in (
        ("18", "PID", ctx.factory),
        ("19", "HP PID+AFF", ctx.high_performance),
        ("20", "PID+NIASA", ctx.niasa(ctx.factory)),
    ):
        tr = simulate(ctx.stage, ctrl, move, 0.3, seed=ctx.seed + 3)
        f, ax = new_figure()
        ax.plot(tr.t * 1e3, tr.reference * 1e9, "k--", lw=1, label="reference")
        ax.plot(tr.t * 1e3, tr.measured * 1e9, lw=0.8, label="measured position")
        ax.set_xlabel("time [ms]")
        ax.set_ylabel("position [nm]")
        ax.set_title(f"Fig. {fig} — typical 50 nm step, {label}")
        ax.grid(True, alpha=0.3)
        tolerance_bands(ax, center=move.distance * 1e9)
        legend_below(ax, ncol=2)
        s.figures.append(
            save(
                f,
                ctx,
                f"fig{fig}_50nm_{label.replace(' ', '_').replace('+', 'p')}.png",
                f"Fig. {fig} — typical 50 nm step, {label}",
            )
        )
    fr = ctx.dahl
    s.text = [
        f"{passes * 10} steps per configuration (the paper: 500), 5 steps up and 5 back, "
        f"{RECORD:g} s of record. The pre-rolling length is x_c = fc/σ = "
        f"{fr.fc / fr.sigma * 1e9:.0f} nm. Measured on re-simulated steps: the 5 µm step slides "
        f"(friction at ≥ 95 % of fc) in {_pct(sliding[('5 µm', 'PID')])} of the factory PID's "
        f"steps and {_pct(sliding[('5 µm', 'HP PID+AFF')])} of the high-performance PID's; the "
        f"50 nm step in {_pct(sliding[('50 nm', 'PID')])} and "
        f"{_pct(sliding[('50 nm', 'HP PID+AFF')])}: it stays in pre-rolling, so all of its "
        "settling is the pre-rolling creep that NIASA shortens.",
        "The high-performance PID carries the interval acceleration feedforward; its peak force "
        f"m·a is {ctx.stage.mass * 0.1 * 1e3:.0f} mN at 5 µm and "
        f"{ctx.stage.mass * 1e-3 * 1e3:.1f} mN at 50 nm, against fc = {fr.fc:g} N and a force "
        f"noise of {ctx.stage.force_noise * 1e3:.1f} mN rms per sample: feedforward cannot "
        "carry these moves through friction, which is why the high-performance PID ends them "
        "nearly as far off as the factory PID (last column).",
    ]
    s.results = {
        "reduction_percent": reductions,
        "sliding_share": {f"{a} {b}": v for (a, b), v in sliding.items()},
    }
    return s
