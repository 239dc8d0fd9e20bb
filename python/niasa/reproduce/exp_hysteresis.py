"""Experiment 1: Dahl hysteresis along a decaying sinusoid (paper Fig. 1)."""

from __future__ import annotations

import numpy as np
from scipy.integrate import solve_ivp

from niasa.friction import Dahl
from niasa.reproduce.context import Context
from niasa.reproduce.figures import legend_below, new_figure, save
from niasa.reproduce.report import Comparison, Section

TITLE = "Dahl hysteresis along a decaying sinusoid (Fig. 1)"


def run(ctx: Context) -> Section:
    d = ctx.dahl
    assert d is not None
    t = np.linspace(0.0, 1.0, 20001)
    path = 1e-6 * np.sin(2 * np.pi * 4 * t) * np.exp(-2.0 * t)
    force = Dahl(d.sigma, d.fc, d.shape).force(path)

    # Independent check: the Dahl ODE dF/dt = sigma (1 - F/fc sgn v)^i v by an implicit solver.
    def rhs(tt: float, f: np.ndarray) -> np.ndarray:
        w = 2 * np.pi * 4
        v = 1e-6 * np.exp(-2.0 * tt) * (w * np.cos(w * tt) - 2.0 * np.sin(w * tt))
        y = max(1.0 - f[0] / d.fc * np.sign(v), 0.0)
        return np.array([d.sigma * y**d.shape * v])

    ode = solve_ivp(rhs, (0, 1), [0.0], t_eval=t, method="LSODA", rtol=1e-9, atol=1e-9 * d.fc)
    ode_err = float(np.max(np.abs(ode.y[0] - force)))

    # Travel from zero force to 95 % of the Coulomb level (the "pre-rolling distance").
    x = np.linspace(0, 2e-6, 200001)
    f_up = Dahl(d.sigma, d.fc, d.shape).force(x)
    x95 = float(x[np.argmax(f_up >= 0.95 * d.fc)])
    # The same from a reversal out of saturation (-fc): the largest travel a swing needs.
    f_rev = Dahl(d.sigma, d.fc, d.shape).force(x, f0=-d.fc)
    x95_rev = float(x[np.argmax(f_rev >= 0.95 * d.fc)])

    fig, ax = new_figure()
    ax.plot(path * 1e9, force, lw=1)
    ax.set_xlabel("displacement [nm]")
    ax.set_ylabel("friction force [N]")
    ax.set_title("Fig. 1 — Dahl model along a decaying sinusoid")
    ax.grid(True, alpha=0.3)
    ax.lines[0].set_label(f"σ = {d.sigma / 1e6:.2f} N/µm, fc = {d.fc:.2f} N")
    legend_below(ax)
    fig1 = save(fig, ctx, "fig01_dahl_hysteresis.png", "Fig. 1: Dahl hysteresis, clockwise loops")

    s = Section(TITLE)
    s.text = [
        "The default stage's friction model (Table 2 means: sigma = 8.66 N/µm, fc = 0.64 N, "
        "shape 1) driven along a 1 µm, 4 Hz sinusoid decaying at 2 1/s. niasa-core integrates the "
        "model exactly over displacement; an implicit ODE solver (scipy LSODA, rtol 1e-9) on the "
        f"time-domain form agrees within {ode_err:.2e} N ({ode_err / d.fc:.1e} fc).",
        f"Measured on this model: from zero force the friction reaches 95 % of fc after "
        f"{x95 * 1e9:.0f} nm (ln 20 · fc/σ for shape 1), and from a reversal out of saturation "
        f"(−fc) after {x95_rev * 1e9:.0f} nm (ln 40 · fc/σ). The paper (sec. 5.1, Fig. 6) "
        "associates its ~600 nm pre-rolling feature with 'the travel required to reach the "
        "saturation point'; with its own Table 2 means both of these travels are shorter "
        f"({x95 / 600e-9:.2f} and {x95_rev / 600e-9:.2f} of 600 nm). What the model's step "
        "response shows at that scale is measured in section 2 (the extremum that starts its "
        "deviation); what the rig's 600 nm measured is not known from the paper.",
    ]
    s.figures = [fig1]
    s.comparisons = [
        Comparison(
            "travel from zero force to 95 % fc",
            "step_test.prerolling_feature",
            x95,
            1e9,
            f"from a saturated reversal: {x95_rev * 1e9:.0f} nm; both below the paper's 600 nm",
            headline=True,
        )
    ]
    s.results = {"ode_max_error_N": ode_err, "x95_m": x95, "x95_from_reversal_m": x95_rev}
    return s
