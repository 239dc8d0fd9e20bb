"""Experiment 10: the effective time constant, theory against the simulated settling tails."""

from __future__ import annotations

import numpy as np

from niasa.control import Controller, Niasa
from niasa.friction import Dahl
from niasa.profiles import point_to_point
from niasa.reproduce.context import Context
from niasa.reproduce.figures import new_figure, save
from niasa.reproduce.report import Section, Table
from niasa.simulation import Start, simulate
from niasa.stage import Stage
from niasa.theory import (
    PREROLLING_SLOPE,
    integrated_decay,
    tail_regime,
    tail_time_constant,
    tail_window,
)
from niasa.trace import Trace

OFFSET = 20e-9
"""Start of the PID set-up: 20 nm from the target with friction at 90 % of Coulomb pointing away
from it, so that closing the error is a reversal into pre-rolling [m]."""


def _case(stage: Stage, ctrl: Controller) -> tuple[Trace, int, int]:
    if isinstance(ctrl, Niasa):
        tr = simulate(stage, ctrl, point_to_point(5e-3, 1.0), 0.6)
        k0, k1 = tail_window(tr, 30e-9, 3e-9)
        return tr, k0, k1
    assert isinstance(stage.friction, Dahl)
    fc = stage.friction.fc
    start = Start(position=1e-3 + OFFSET, friction=0.9 * fc, integrator=0.9 * fc)
    tr = simulate(stage, ctrl, np.full(24000, 1e-3), 3.0, start=start)
    k0 = int(0.02 * stage.sample_rate)
    k1 = k0 + int(np.argmax(np.abs(tr.error[k0:]) < abs(tr.error[k0]) / 5.0))
    return tr, k0, k1


def run(ctx: Context) -> Section:
    s = Section("The effective time constant: theory against the simulated settling tails")
    # The law itself: noise and quantisation off, so the tail is the deterministic creep.
    clean = ctx.stage.replace(sensor_noise=0.0, force_noise=0.0, encoder_resolution=0.0)
    pid = ctx.factory
    ctrls: dict[str, Controller] = {
        "PID": pid,
        "PID+NIASA σ̂=4": ctx.niasa(pid, 4e6),
        "PID+NIASA σ̂=8": ctx.niasa(pid, 8e6),
    }
    rows, sliding, results = [], [], []
    fig, ax = new_figure()
    for sigma in (4.5e6, 8.66e6, 13e6):
        stage = clean.replace(friction=Dahl(sigma, ctx.dahl.fc))
        for name, ctrl in ctrls.items():
            tr, k0, k1 = _case(stage, ctrl)
            regime = tail_regime(tr, stage, k0, k1)
            try:
                measured, predicted = integrated_decay(tr, stage, ctrl, k0, k1)
            except ValueError:
                measured = predicted = float("nan")
            span = (k1 - k0) * stage.period
            tau_fit = span / measured if measured > 0 else float("nan")
            tau_law = span / predicted if predicted > 0 else float("nan")
            nominal = float(
                tail_time_constant(ctrl, sigma, ctrl.sigma_hat if isinstance(ctrl, Niasa) else 0.0)
            )
            cells = [
                f"{sigma / 1e6:.2f}",
                name,
                f"{regime.reversals}",
                f"{regime.slope_ratio:.2f}",
                f"{tau_fit * 1e3:.2f}",
            ]
            # Inertia is negligible when the tail is slow against the pre-rolling resonance.
            omega = np.sqrt((regime.slope_ratio * sigma + pid.kp) / stage.mass)
            if regime.prerolling:
                rows.append(
                    [
                        *cells,
                        f"{tau_law * 1e3:.2f}",
                        f"{100 * (tau_fit / tau_law - 1):+.1f}",
                        f"{nominal * 1e3:.2f}",
                        f"{tau_law * omega:.0f}",
                    ]
                )
            else:
                sliding.append(cells)
            results.append(
                {
                    "sigma": sigma,
                    "controller": name,
                    "prerolling": regime.prerolling,
                    "reversals": regime.reversals,
                    "slope_ratio": regime.slope_ratio,
                    "tau_simulated_s": tau_fit,
                    "tau_law_s": tau_law if regime.prerolling else None,
                    "tau_nominal_s": nominal,
                }
            )
            if sigma == 8.66e6:
                t = tr.t[k0:k1] - tr.t[k0]
                style = "-" if regime.prerolling else ":"
                label = name + ("" if regime.prerolling else " (sliding)")
                ax.semilogy(t * 1e3, np.abs(tr.error[k0:k1]) * 1e9, style, lw=1, label=label)
    ax.set_xlabel("time from the start of the tail [ms]")
    ax.set_ylabel("|position error| [nm]")
    ax.set_title("Settling tails, σ = 8.66 N/µm (noise and quantisation off)")
    ax.grid(True, alpha=0.3, which="both")
    ax.legend(fontsize=8, loc="upper right")  # the tails decay away from it
    s.figures.append(save(fig, ctx, "fig_tau_tails.png", "Settling tails on a log scale"))
    head = ["σ [N/µm]", "controller", "velocity reversals", "median σ′/σ", "simulated"]
    s.tables.append(
        Table(
            "Tails in pre-rolling: time constants [ms], simulated (span / ln(e0/e1)) against the "
            "law with the slopes recorded along the tail (span / ∫dt/τ), and the law at the "
            "nominal slopes σ, σ̂",
            [
                *head,
                "law (recorded slopes)",
                "difference [%]",
                "law (nominal σ, σ̂)",
                "τ·ω_pr",
            ],
            rows,
        )
    )
    s.tables.append(
        Table(
            f"Sliding tails (no reversal, median σ′/σ below {PREROLLING_SLOPE:g}): the "
            "inertia-free pre-rolling law does not apply; simulated time constant [ms] only",
            head,
            sliding or [["—", "none", "", "", ""]],
        )
    )
    diffs = [(abs(float(r[6])), float(r[8])) for r in rows if "nan" not in r[6]]
    agree = [d for d, _ in diffs]
    off = [tw for d, tw in diffs if d > 15.0]
    close = [tw for d, tw in diffs if d <= 15.0]
    s.text = [
        "With inertia negligible near the target, the error decays as exp(−t/τ) with "
        "τ = τ_d (σ′ + kP)/(kP + σ̂′) under NIASA and τ = (σ′ + kP)/kI under the PID alone "
        "(`niasa.theory`). The law holds only while the contact is in pre-rolling, so each tail "
        "is first classified (`niasa.theory.tail_regime`): in pre-rolling when the velocity "
        f"reverses inside it or the true friction's slope for motion towards the target stays "
        f"(median) above {PREROLLING_SLOPE:g} σ. Only those tails are compared with the law; "
        "sliding tails are counted apart.",
        "σ′ and σ̂′ change along the tail, so the comparison uses the decay the law predicts from "
        "the slopes recorded along the same samples. NIASA: the tail of a 5 mm move from its last "
        "exit of ±30 nm to ±3 nm. PID: the stage 20 nm from its target with friction at 90 % of "
        "Coulomb pointing away (it arrived the other way), so closing the error is a reversal "
        "into pre-rolling, down by a factor 5. Noise and quantisation are off.",
        f"{len(rows)} of {len(rows) + len(sliding)} tails are in pre-rolling; on them the "
        "simulated time constant departs from the law by "
        + (f"{min(agree):.1f} … {max(agree):.1f} %." if agree else "n/a.")
        + " The law neglects inertia, which holds when the tail is slow against the pre-rolling "
        "resonance, τ·ω_pr ≫ 1 with ω_pr = sqrt((σ′ + kP)/m) (last column): "
        + (
            f"the tails within 15 % of the law have τ·ω_pr ≥ {min(close):.0f}, those beyond it "
            f"τ·ω_pr ≤ {max(off):.0f}."
            if close and off
            else "every pre-rolling tail is within 15 % of the law."
            if close
            else "no tail is within 15 % of the law."
        ),
    ]
    s.results = {"rows": results}
    return s
