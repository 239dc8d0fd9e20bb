"""Experiment 2: the linear model against the friction stage, and the step response test
(paper Figs. 3-4, section 5.1)."""

from __future__ import annotations

import numpy as np

from niasa.identify import step_response_test
from niasa.profiles import point_to_point
from niasa.reproduce.context import Context
from niasa.reproduce.figures import new_figure, save
from niasa.reproduce.report import Comparison, Section, Table
from niasa.simulation import simulate

STEP = 100e-6
"""The paper's step [m]."""

ACCEL = 30.0
"""Acceleration of the profiled step [m/s²]: fast enough to ring, 54 N peak force, within the
amplifier (the paper: 'a profiled step … that produces a number of velocity reversals while
keeping within the amplifier limits'; it does not give the profile)."""


def run(ctx: Context) -> Section:
    pid = ctx.factory
    move = point_to_point(STEP, ACCEL)
    linear = simulate(ctx.stage.replace(friction=None), pid, move, 1.0, noise=False)
    real = simulate(ctx.stage, pid, move, 1.0, seed=ctx.seed)
    test = step_response_test(real, linear)

    fig, (a, b) = new_figure(2, 1, figsize=(6.4, 7.0))
    for ax, scale, unit, lim in ((a, 1e-6, "µm", None), (b, 1e-9, "nm", 1000.0)):
        ax.plot(
            linear.t * 1e3, (linear.measured - STEP) / scale, label="linear model (no friction)"
        )
        ax.plot(real.t * 1e3, (real.measured - STEP) / scale, label="stage with Dahl friction")
        ax.set_xlabel("time [ms]")
        ax.set_ylabel(f"position − target [{unit}]")
        ax.grid(True, alpha=0.3)
        ax.legend()
        if lim:
            ax.set_ylim(-lim, lim)
            ax.set_xlim(0, 300)
    a.set_title("Fig. 3 — 100 µm step, factory PID, no feedforward")
    b.set_title("Fig. 4 — the last micrometre")
    figs = [
        save(
            fig, ctx, "fig03_04_linear_vs_friction.png", "Figs. 3–4: linear model vs friction stage"
        )
    ]
    ax = test.plot(scale=1e-6)
    ax.set_title("Step response test (sec. 5.1, Figs. 3–4): extrema of both responses")
    figs.append(
        save(
            ax.figure,
            ctx,
            "fig_step_test.png",
            "Step response test (sec. 5.1): extrema, departure shaded",
        )
    )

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
    s = Section(
        2, "Linear model vs friction stage: 100 µm step and its last micrometre (Figs. 3–4)"
    )
    s.figures = figs
    s.tables = [
        Table(
            "Extrema of the response with friction",
            ["#", "time [ms]", "distance [nm]", "interval to next [ms]", "linear prediction [ms]"],
            rows,
        )
    ]
    kp = pid.kp
    fc = ctx.stage.friction.fc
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
            note=f"departure at the Coulomb band: 2fc/kP = {2 * fc / kp * 1e6:.1f} µm for this "
            "tuning; quantised by the extrema",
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
        f"In this model the responses part when the swing falls into the Coulomb band of the "
        f"proportional loop: below |e| ≈ fc/kP = {fc / kp * 1e6:.2f} µm the restoring force no "
        "longer overcomes the Coulomb level, the stage stops in pre-rolling and the integrator "
        "creeps it in without further reversals. 2·fc/kP = "
        f"{2 * fc / kp * 1e6:.2f} µm is the scale of the paper's 3.8 µm. The pre-rolling length "
        f"fc/σ = {fc / ctx.stage.friction.sigma * 1e9:.0f} nm does not set the departure (see "
        "section 1 on the paper's 600 nm). The linear model of this tuning rings at "
        f"about {1 / (2 * interval):.0f} Hz, so its extrema are closer "
        "together than the paper's 8 ms: the paper's linear model is its own fit of the rig, "
        "which is not given.",
    ]
    s.results = {
        "departure_interval": test.departure,
        "distance_m": test.distance,
        "feature_m": test.feature,
        "fc_over_kp_m": fc / kp,
        "linear_interval_s": interval,
    }
    return s
