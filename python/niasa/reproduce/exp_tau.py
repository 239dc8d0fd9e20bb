"""Experiment 10: the effective time constant, theory against the simulated settling tails."""

from __future__ import annotations

import numpy as np

from niasa.controllers import Niasa, Pid
from niasa.friction import Dahl
from niasa.profiles import point_to_point
from niasa.reproduce.context import Context
from niasa.reproduce.figures import new_figure, save
from niasa.reproduce.report import Section, Table
from niasa.simulation import Start, simulate
from niasa.stage import Stage
from niasa.theory import integrated_decay, tail_time_constant
from niasa.trace import Trace

OFFSET = 20e-9
"""Start of the PID set-up: 20 nm from the target with friction at 90 % of Coulomb pointing away
from it, so that closing the error is a reversal into pre-rolling [m]."""


def _tail(tr: Trace, high: float, low: float) -> tuple[int, int]:
    """Samples from the last exit of ±``high`` after the move to the first entry into ±``low``."""
    after = tr.t >= tr.move_end
    out = np.flatnonzero(after & (np.abs(tr.error) > high))
    k0 = int(out[-1]) + 1 if out.size else int(np.argmax(after))
    k1 = k0 + int(np.argmax(np.abs(tr.error[k0:]) < low))
    return k0, k1


def _case(stage: Stage, ctrl: Pid | Niasa) -> tuple[Trace, int, int]:
    if isinstance(ctrl, Niasa):
        tr = simulate(stage, ctrl, point_to_point(5e-3, 1.0), 0.6)
        k0, k1 = _tail(tr, 30e-9, 3e-9)
        return tr, k0, k1
    fc = stage.friction.fc
    start = Start(position=1e-3 + OFFSET, friction=0.9 * fc, integrator=0.9 * fc)
    tr = simulate(stage, ctrl, np.full(24000, 1e-3), 3.0, start=start)
    k0 = int(0.02 * stage.sample_rate)
    k1 = k0 + int(np.argmax(np.abs(tr.error[k0:]) < abs(tr.error[k0]) / 5.0))
    return tr, k0, k1


def run(ctx: Context) -> Section:
    s = Section(10, "The effective time constant: theory against the simulated settling tails")
    # The law itself: noise and quantisation off, so the tail is the deterministic creep.
    clean = ctx.stage.replace(sensor_noise=0.0, force_noise=0.0, encoder_resolution=0.0)
    pid = ctx.factory
    ctrls: dict[str, Pid | Niasa] = {
        "PID": pid,
        "PID+NIASA σ̂=4": ctx.niasa(pid, 4e6),
        "PID+NIASA σ̂=8": ctx.niasa(pid, 8e6),
    }
    rows, results = [], []
    fig, ax = new_figure()
    for sigma in (4.5e6, 8.66e6, 13e6):
        stage = clean.replace(friction=Dahl(sigma, ctx.stage.friction.fc))
        for name, ctrl in ctrls.items():
            tr, k0, k1 = _case(stage, ctrl)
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
            rows.append(
                [
                    f"{sigma / 1e6:.2f}",
                    name,
                    f"{tau_fit * 1e3:.2f}",
                    f"{tau_law * 1e3:.2f}",
                    f"{100 * (tau_fit / tau_law - 1):+.1f}",
                    f"{nominal * 1e3:.2f}",
                ]
            )
            results.append(
                {
                    "sigma": sigma,
                    "controller": name,
                    "tau_simulated_s": tau_fit,
                    "tau_law_s": tau_law,
                    "tau_nominal_s": nominal,
                }
            )
            if sigma == 8.66e6:
                t = tr.t[k0:k1] - tr.t[k0]
                ax.semilogy(t * 1e3, np.abs(tr.error[k0:k1]) * 1e9, lw=1, label=name)
    ax.set_xlabel("time from the start of the tail [ms]")
    ax.set_ylabel("|position error| [nm]")
    ax.set_title("Pre-rolling tails, σ = 8.66 N/µm (noise and quantisation off)")
    ax.grid(True, alpha=0.3, which="both")
    ax.legend(fontsize=8, loc="upper right")  # the tails decay away from it
    s.figures.append(save(fig, ctx, "fig_tau_tails.png", "Pre-rolling tails on a log scale"))
    s.tables.append(
        Table(
            "Tail time constants [ms]: simulated (span / ln(e0/e1)) against the law with the "
            "slopes recorded along the tail (span / ∫dt/τ), and the law at the nominal slopes σ, σ̂",
            [
                "σ [N/µm]",
                "controller",
                "simulated",
                "law (recorded slopes)",
                "difference [%]",
                "law (nominal σ, σ̂)",
            ],
            rows,
        )
    )
    s.text = [
        "With inertia negligible near the target, the error decays as exp(−t/τ) with "
        "τ = τ_d (σ′ + kP)/(kP + σ̂′) under NIASA and τ = (σ′ + kP)/kI under the PID alone "
        "(`niasa.theory`). σ′ and σ̂′ change along the tail, so the table compares the decay "
        "the loop produced with the decay the law predicts from the slopes recorded along the "
        "same samples. NIASA: the tail of a 5 mm move from its last exit of ±30 nm to ±3 nm. "
        "PID: the stage 20 nm from its target with friction at 90 % of Coulomb pointing away "
        "(it arrived the other way), so closing the error is a reversal into pre-rolling, "
        "down by a factor 5. Noise and quantisation are off so the tail is the law's creep.",
        "Departures of more than a few per cent come from inertia: with σ̂ = 8 N/µm (and stiff "
        "true friction) the tail rings at the pre-rolling resonance, whose micro-reversals "
        "relax the friction and speed the decay beyond the inertia-free law. With noise on "
        "(every other section) dither makes such micro-reversals all the time.",
    ]
    s.results = {"rows": results}
    return s
