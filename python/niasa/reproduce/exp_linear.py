"""Experiment 2: the linear model against the friction stage, and the step response test
(paper Figs. 3-4, section 5.1)."""

from __future__ import annotations

from typing import Any

import numpy as np

from niasa.identify import step_response_test
from niasa.identify.step_test import StepTest
from niasa.profiles import point_to_point
from niasa.reproduce.context import Context
from niasa.reproduce.figures import legend_below, new_figure, save
from niasa.reproduce.report import Comparison, Section, Table
from niasa.simulation import simulate
from niasa.trace import Trace

STEP = 100e-6
"""The paper's step [m]."""

ACCEL = 30.0
"""Acceleration of the profiled step [m/s²]: fast enough to ring, 54 N peak force, within the
amplifier (the paper: 'a profiled step … that produces a number of velocity reversals while
keeping within the amplifier limits'; it does not give the profile)."""


def _settled_by(trace: Trace, band: float) -> float:
    """Time [s] after which ``|measured − STEP|`` stays within ``band`` [m]."""
    out = np.flatnonzero(np.abs(trace.measured - STEP) > band)
    return float(trace.t[out[-1] + 1]) if out.size and out[-1] + 1 < trace.t.size else 0.0


def _linear_vs_friction(linear: Trace, real: Trace) -> Any:
    """Figs. 3–4: the whole step up to where both responses have entered ±1 % of it (twice
    that time), and the last micrometre; one legend, in the top panel's free upper right."""
    fig, (a, b) = new_figure(2, 1, figsize=(6.4, 7.0))
    zoom = 2e3 * max(_settled_by(linear, 0.01 * STEP), _settled_by(real, 0.01 * STEP))
    for ax, scale, unit, lim, span in ((a, 1e-6, "µm", None, zoom), (b, 1e-9, "nm", 1000.0, 300.0)):
        ax.plot(
            linear.t * 1e3, (linear.measured - STEP) / scale, label="linear model (no friction)"
        )
        ax.plot(real.t * 1e3, (real.measured - STEP) / scale, label="stage with Dahl friction")
        ax.set_xlabel("time [ms]")
        ax.set_ylabel(f"position − target [{unit}]")
        ax.grid(True, alpha=0.3)
        ax.set_xlim(0, span)
        if lim:
            ax.set_ylim(-lim, lim)
    a.legend(loc="upper right", fontsize="small")
    a.set_title("Fig. 3 — 100 µm step, factory PID, no feedforward")
    b.set_title("Fig. 4 — the last micrometre")
    return fig


def _step_test_figure(test: StepTest, linear: Trace, real: Trace, band: float | None) -> Any:
    """Both responses as |distance from target| on a log axis, their extrema marked, zoomed on
    the time up to the departure and a little beyond; the departing interval shaded, the last
    extremum on schedule and the one starting the departure annotated, and the proportional
    loop's Coulomb band fc/kP drawn."""
    fig, ax = new_figure(figsize=(6.4, 4.8))
    k = test.departure
    ends = [test.linear_times[-1] if test.linear_times.size else 0.0]
    if k is not None:
        ends.append(test.times[min(k + 1, test.times.size - 1)])
    span = 1.6e3 * max(ends)
    for tr, color, label in ((linear, "C0", "linear model"), (real, "C1", "stage with friction")):
        keep = tr.t >= test.times[0] / 2
        ax.semilogy(
            tr.t[keep] * 1e3,
            np.abs(tr.measured[keep] - STEP) * 1e6,
            color=color,
            lw=0.7,
            alpha=0.6,
            label=f"{label}, |position − target|",
        )
    ax.semilogy(
        test.linear_times * 1e3,
        np.abs(test.linear_distances) * 1e6,
        "o",
        color="C0",
        ms=5,
        label="linear extrema",
    )
    ax.semilogy(
        test.times * 1e3, np.abs(test.distances) * 1e6, "s", color="C1", ms=5, label="real extrema"
    )
    if band is not None:
        ax.axhline(band * 1e6, color="0.4", ls=":", lw=1, label=f"fc/kP = {band * 1e6:.2f} µm")
    if k is not None and k + 1 < test.times.size:
        t0, t1 = test.times[k] * 1e3, test.times[k + 1] * 1e3
        ax.axvspan(
            t0,
            t1,
            color="C3",
            alpha=0.2,
            lw=0,
            label=(
                f"departure: interval {k} took {test.intervals[k] * 1e3:.2f} ms, "
                f"linear {test.predicted[k] * 1e3:.2f} ms"
            ),
        )
        ax.axvline(t0, color="C3", lw=0.8)
        notes = [(test.times[k], test.feature, f"departs at {test.feature * 1e6:.2f} µm")]
        if k >= 1:
            notes.append(
                (
                    test.times[k - 1],
                    test.distance,
                    f"last on schedule: {test.distance * 1e6:.1f} µm",
                )
            )
        for t, d, text in notes:
            ax.annotate(
                text,
                (t * 1e3, d * 1e6),
                xytext=(12, 10),
                textcoords="offset points",
                fontsize=8,
                color="C3",
                arrowprops={"arrowstyle": "->", "color": "C3", "lw": 0.8},
            )
    later = test.times[test.times * 1e3 > span]
    if later.size:
        ax.text(
            0.99,
            0.97,
            f"next real extremum at {later[0] * 1e3:.0f} ms →",
            transform=ax.transAxes,
            ha="right",
            va="top",
            fontsize=8,
            color="C1",
        )
    ax.set_xlim(0, span)
    ax.set_ylim(1e-2, 2 * STEP * 1e6)
    ax.set_xlabel("time [ms]")
    ax.set_ylabel("|position − target| [µm]")
    ax.set_title("Step response test (sec. 5.1): where the responses part")
    ax.grid(True, which="both", alpha=0.3)
    legend_below(ax)
    return fig


def run(ctx: Context) -> Section:
    pid = ctx.factory
    move = point_to_point(STEP, ACCEL)
    linear = simulate(ctx.stage.replace(friction=None), pid, move, 1.0, noise=False)
    real = simulate(ctx.stage, pid, move, 1.0, seed=ctx.seed)
    test = step_response_test(real, linear)

    figs = [
        save(
            _linear_vs_friction(linear, real),
            ctx,
            "fig03_04_linear_vs_friction.png",
            "Figs. 3–4: linear model vs friction stage",
        ),
        save(
            _step_test_figure(test, linear, real, ctx.dahl.fc / pid.kp),
            ctx,
            "fig_step_test.png",
            "Step response test (sec. 5.1): |distance from target| of both responses and their "
            "extrema, log scale; the first interval off the linear schedule shaded",
        ),
    ]

    interval = (
        float(np.median(np.diff(test.linear_times))) if test.linear_times.size > 1 else np.nan
    )
    rows = [
        [
            f"{k}",
            f"{test.times[k] * 1e3:.2f}",
            f"{test.distances[k] * 1e9:.0f}",
            f"{test.intervals[k] * 1e3:.2f}" if k < test.intervals.size else "",
            f"{test.predicted[k] * 1e3:.2f}" if k < test.predicted.size else "",
        ]
        for k in range(min(test.times.size, 10))
    ]
    s = Section("Linear model vs friction stage: 100 µm step and its last micrometre (Figs. 3–4)")
    s.figures = figs
    s.tables = [
        Table(
            "Extrema of the response with friction",
            ["#", "time [ms]", "distance [nm]", "interval to next [ms]", "linear prediction [ms]"],
            rows,
        )
    ]
    kp = pid.kp
    fc = ctx.dahl.fc
    s.comparisons = [
        Comparison(
            "linear model: time between extrema",
            "step_test.linear_extremum_spacing",
            interval,
            1e3,
            "median interval between successive linear extrema",
        ),
        Comparison(
            "linear beyond (last extremum on schedule)",
            "step_test.linear_beyond",
            test.distance,
            1e6,
            note=f"the measured extrema put the departure between {test.feature * 1e6:.2g} and "
            f"{test.distance * 1e6:.2g} µm (the first extremum off the linear schedule and the "
            f"last on it); 2fc/kP = {2 * fc / kp * 1e6:.1f} µm "
            + ("lies in" if test.feature <= 2 * fc / kp <= test.distance else "lies outside")
            + " that range",
            headline=True,
        ),
        Comparison(
            "pre-rolling feature (extremum starting the deviation)",
            "step_test.prerolling_feature",
            test.feature,
            1e9,
        ),
    ]
    s.text = [
        f"A 100 µm step profiled at {ACCEL:g} m/s² under the factory PID without feedforward, on "
        "the friction-free linear model and on the stage with friction and noise. The step "
        "response test (`niasa.identify.step_response_test`, deviation 0.5) compares the times "
        "between successive extrema.",
        *_departure_text(test, fc, kp, fc / ctx.dahl.sigma),
        f"The linear model of this tuning rings at about {1 / (2 * interval):.0f} Hz, so its "
        "extrema are closer together than the paper's 8 ms: the paper's linear model is its own "
        "fit of the rig, which is not given.",
    ]
    s.results = {
        "departure_interval": test.departure,
        "distance_m": test.distance,
        "feature_m": test.feature,
        "fc_over_kp_m": fc / kp,
        "departure_range_m": [test.feature, test.distance],
        "linear_interval_s": interval,
    }
    return s


def _departure_text(test: StepTest, fc: float, kp: float, prerolling: float) -> list[str]:
    """What the run measured about where the two responses part, and where the two candidate
    scales (the proportional loop's Coulomb band 2fc/kP, the pre-rolling length fc/σ [m]) fall
    against that measured range."""
    lo, hi = test.feature, test.distance
    if not (np.isfinite(lo) and np.isfinite(hi)):
        return ["The two responses do not part within the recorded extrema."]

    def where(x: float) -> str:
        return "inside" if lo <= x <= hi else "outside"

    return [
        f"Measured: the responses part between the extremum at {hi * 1e6:.2f} µm from the "
        f"target (the last on the linear schedule) and the one at {lo * 1e6:.2f} µm (the first "
        f"off it), so the extrema place the departure in {lo * 1e6:.2f}–{hi * 1e6:.2f} µm; the "
        f"paper's 3.8 µm is {where(3.8e-6)} that range. Of the two scales a reader might "
        f"expect, the Coulomb band of the proportional loop, 2·fc/kP = "
        f"{2 * fc / kp * 1e6:.2f} µm, is {where(2 * fc / kp)} it, and the pre-rolling length "
        f"fc/σ = {prerolling * 1e9:.0f} nm is {where(prerolling)} it; the extrema do not "
        "resolve the departure more finely.",
    ]
