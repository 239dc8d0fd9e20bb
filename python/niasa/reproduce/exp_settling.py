"""Experiments 5, 6 and 8: step campaigns with and without NIASA (Figs. 10-13, 15-20)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from niasa.controllers import Niasa, Pid
from niasa.friction import Dahl
from niasa.montecarlo import CampaignResult, StepPattern, campaign
from niasa.profiles import PointToPoint, point_to_point
from niasa.reproduce.context import Context
from niasa.reproduce.figures import legend_below, new_figure, save
from niasa.reproduce.report import Comparison, Figure, Section, Table
from niasa.simulation import simulate
from niasa.trace import CHANNELS, Trace

RECORD = 3.0
"""Record after each move [s]: long enough for the factory PID's slow pre-rolling tail to reach
±3 nm in (almost) every step, so that the means are not censored. The paper does not state its
record length."""

TOLERANCES = np.array([3, 5, 10, 20, 50, 100]) * 1e-9
"""The paper's settling tolerances [m]."""


@dataclass(frozen=True)
class Setup:
    """One step experiment: a base PID, its move, and how many passes."""

    label: str
    base: str
    pid: Pid
    move: PointToPoint
    passes: int
    tolerances: tuple[float, ...] = tuple(TOLERANCES)


def run_campaign(ctx: Context, setup: Setup, key: str) -> CampaignResult:
    """The campaign of ``setup`` (cached in the context under ``key``)."""
    if key not in ctx.cache:
        ctrls: dict[str, Pid | Niasa] = {
            setup.base: setup.pid,
            f"{setup.base}+NIASA": ctx.niasa(setup.pid),
        }
        ctx.cache[key] = campaign(
            ctx.stage,
            ctrls,
            setup.move,
            StepPattern(5, 5, setup.passes),
            tolerances=setup.tolerances,
            seed=ctx.seed,
            record=RECORD,
            workers=ctx.workers,
            progress=ctx.progress,
        )
    return ctx.cache[key]


def reduction_table(result: CampaignResult, base: str) -> tuple[Table, np.ndarray]:
    """Per-tolerance means, stds and reductions with bootstrap intervals."""
    other = f"{base}+NIASA"
    s = result.summary()
    red = result.reduction(base, other)
    rows = []
    for tol in result.tolerances:
        a, b, r = s.loc[(base, tol)], s.loc[(other, tol)], red.loc[tol]
        rows.append(
            [
                f"±{tol * 1e9:g} nm",
                f"{a['mean'] * 1e3:.1f} ± {a['std'] * 1e3:.1f}",
                f"{b['mean'] * 1e3:.1f} ± {b['std'] * 1e3:.1f}",
                f"{r['reduction']:.1f} [{r['ci_low']:.1f}, {r['ci_high']:.1f}]",
                f"{int(a['not_settled'])} / {int(b['not_settled'])}",
            ]
        )
    table = Table(
        "Mean settling time ± 1 std [ms], reduction of the mean [%] with 95 % bootstrap interval",
        ["tolerance", base, other, "reduction", "not settled (base / NIASA)"],
        rows,
    )
    return table, red["reduction"].to_numpy()


@dataclass(frozen=True, eq=False)
class ExampleTrace(Trace):
    """A campaign step re-simulated in full (:func:`example_traces`), with the friction drawn
    for it, so that a figure can say which step it shows."""

    drawn: Dahl | None = None


def example_traces(
    ctx: Context,
    setup: Setup,
    result: CampaignResult,
    controller: Pid | Niasa,
    count: int | None = None,
    record: float = 1.0,
) -> list[Trace]:
    """``count`` steps (default ``ctx.counts.example_traces``) re-simulated with their drawn
    friction, each after one warm-up step back, recorded in full for ``record`` [s] after the
    move (the campaign itself keeps only metrics). The same steps for every controller."""
    rng = np.random.default_rng(ctx.seed + 11)
    rows = result.steps[result.steps.controller == setup.base]
    picks = rng.choice(len(rows), size=count or ctx.counts.example_traces, replace=False)
    fs = ctx.stage.sample_rate
    d = setup.move.distance
    back = point_to_point(-d, setup.move.accel, setup.move.vmax, setup.move.jerk, start=d)
    fwd = point_to_point(d, setup.move.accel, setup.move.vmax, setup.move.jerk)
    n_back = round((back.duration + 0.3) * fs)
    n_fwd = round((fwd.duration + record) * fs)
    t_back = np.arange(n_back) / fs
    t_fwd = np.arange(n_fwd) / fs
    positions = np.concatenate([back.sample(t_back)[0], fwd.sample(t_fwd)[0]])
    traces = []
    for k in picks:
        row = rows.iloc[int(k)]
        stage = ctx.stage.replace(friction=Dahl(row.sigma, row.fc, ctx.stage.friction.shape))
        tr = simulate(stage, controller, positions, len(positions) / fs, seed=ctx.seed + int(k))
        cut = slice(n_back, None)
        traces.append(
            ExampleTrace(
                **{c: getattr(tr, c)[cut] - (tr.t[n_back] if c == "t" else 0.0) for c in CHANNELS},
                move_end=fwd.duration,
                drawn=stage.friction,
            )
        )
    return traces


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
    traces: list[Trace],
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
    traces: list[Trace],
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


def _zoom_on_bands(ax: Any, traces: list[Trace], bands: tuple[float, ...], span: float) -> None:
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


def _step_section(
    ctx: Context, number: int, title: str, setup: Setup, key: str, figs: dict[str, str]
) -> Section:
    result = run_campaign(ctx, setup, key)
    table, reductions = reduction_table(result, setup.base)
    s = Section(number, title)
    fig_campaign = plot_campaign(ctx, result, figs["campaign"], figs["campaign_title"])
    s.figures.append(fig_campaign)
    s.tables.append(table)
    s.comparisons = [
        *move_comparisons(setup.move, key),
        Comparison(
            "smallest reduction over the tolerances",
            f"{key}.reduction_min",
            np.min(reductions),
            note="at ±100 nm, reached before pre-rolling dominates",
            headline=True,
        ),
        Comparison(
            "largest reduction over the tolerances",
            f"{key}.reduction_max",
            np.max(reductions),
            note="inside pre-rolling: PID creeps with (σ′+kP)/kI",
            headline=True,
        ),
    ]
    summary = result.summary()
    s.results = {
        "steps_per_controller": int(len(result.steps) // 2),
        "record_s": RECORD,
        "summary": summary.reset_index().to_dict(orient="list"),
        "reduction_percent": dict(
            zip(result.tolerances.tolist(), reductions.tolist(), strict=True)
        ),
    }
    return s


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
        5,
        "Experiment 1: factory PID vs PID+NIASA, 5 mm at 1 m/s² (Figs. 10–13)",
        setup,
        "exp1",
        {
            "campaign": "fig10_exp1_settling.png",
            "campaign_title": "Fig. 10 — 5 mm steps, factory PID",
        },
    )
    pid_traces = example_traces(ctx, setup, ctx.cache["exp1"], setup.pid, record=2.0)
    niasa_traces = example_traces(ctx, setup, ctx.cache["exp1"], ctx.niasa(setup.pid))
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
    n = int(len(ctx.cache["exp1"].steps) // 2)
    s.text = [
        f"{n} steps per controller (passes of 5 steps up and 5 back over 25 mm, friction drawn per "
        f"step from Table 2's spread, paired noise), {RECORD:g} s of record after each move. "
        "Figs. 11–13 re-simulate three of the drawn steps in full, each after one step back.",
        "The PID's tail is the pre-rolling creep the paper describes: inside the pre-rolling "
        "regime the loop is a stiff spring, and the integrator closes the remaining error with "
        "the time constant (σ′ + kP)/kI ≈ 0.2 s for this tuning (section 10). NIASA raises the "
        "integral gain with the model's slope and shortens that time constant about tenfold, so "
        "the reduction is largest at the tolerances reached inside pre-rolling.",
    ]
    return s


def experiment_2(ctx: Context) -> Section:
    """High-performance PID + acceleration feedforward vs + NIASA, 5 mm at 10 m/s² (Fig. 15)."""
    setup = setup_exp2(ctx)
    s = _step_section(
        ctx,
        6,
        "Experiment 2: high-performance PID + acceleration feedforward vs + NIASA, "
        "5 mm at 10 m/s² (Fig. 15)",
        setup,
        "exp2",
        {
            "campaign": "fig15_exp2_settling.png",
            "campaign_title": "Fig. 15 — 5 mm steps, high-performance PID + AFF",
        },
    )
    n = int(len(ctx.cache["exp2"].steps) // 2)
    s.text = [
        f"{n} steps per controller (500 in the paper), {RECORD:g} s of record after each move. "
        "Acceleration feedforward is the moving mass (1.8 kg), which leaves the stage close to "
        "the target when the profile ends; what remains is settling in pre-rolling.",
    ]
    return s


def experiment_small(ctx: Context) -> Section:
    """5 µm at 0.1 m/s² and 50 nm at 1 mm/s², both PIDs with and without NIASA (Figs. 16-20)."""
    passes = ctx.counts.small_passes
    s = Section(8, "Small steps: 5 µm and 50 nm (Figs. 16–20)")
    tol_5um = np.array([3, 5, 10, 20, 50]) * 1e-9
    tol_50nm = np.array([3, 5, 10, 20]) * 1e-9
    rows = []
    reductions = {}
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
            table, red = reduction_table(result, base)
            table.title = f"{size} steps, {base}: " + table.title
            s.tables.append(table)
            reductions[f"{size} {base}"] = red.tolist()
            rows.append([size, base, f"{red.min():.1f}", f"{red.max():.1f}"])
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
            "Reduction of the mean settling time [%]",
            ["step", "base PID", "smallest", "largest"],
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
    s.text = [
        f"{passes * 10} steps per configuration (the paper: 500), 5 steps up and 5 back, "
        f"{RECORD:g} s of record. The 5 µm step leaves the pre-rolling regime briefly; the 50 nm "
        "step stays inside it (x_c = fc/σ ≈ 74 nm).",
    ]
    s.results = {"reduction_percent": reductions}
    return s
