"""Experiment 10: the effective time constant, theory against fitted settling tails."""

from __future__ import annotations

import numpy as np

from niasa.controllers import Niasa, Pid
from niasa.friction import Dahl
from niasa.profiles import point_to_point
from niasa.reproduce.context import Context
from niasa.reproduce.figures import new_figure, save
from niasa.reproduce.report import Section, Table
from niasa.simulation import simulate
from niasa.trace import Trace


def tail_fit(tr: Trace, high: float = 100e-9, low: float = 5e-9) -> tuple[float, slice]:
    """Time constant [s] of an exponential fitted to the settling tail: ln|e| against time over
    the last monotone stretch (after the last sign change of the true error) between ``high``
    and ``low`` [m]; NaN if fewer than 10 samples qualify."""
    err = tr.reference - tr.position
    k_end = len(err)
    sign_change = np.flatnonzero(np.diff(np.sign(err)) != 0)
    k0 = int(sign_change[-1]) + 1 if sign_change.size else 0
    sel = np.flatnonzero((np.abs(err) <= high) & (np.abs(err) >= low))
    sel = sel[(sel >= k0) & (sel < k_end)]
    if sel.size < 10:
        return float("nan"), slice(0, 0)
    slope = np.polyfit(tr.t[sel], np.log(np.abs(err[sel])), 1)[0]
    return (-1.0 / slope if slope < 0 else float("nan")), slice(int(sel[0]), int(sel[-1]) + 1)


def local_slope(x: np.ndarray, f: np.ndarray) -> float:
    """Slope dF/dx [N/m] by least squares over a window."""
    if x.size < 3 or np.ptp(x) == 0:
        return float("nan")
    return float(np.polyfit(x, f, 1)[0])


def theory(ctrl: Pid | Niasa, sigma_true: float, sigma_model: float) -> float:
    """The inertia-free tail time constant [s]: tau_d (σ' + kP)/(kP + σ̂') for NIASA,
    (σ' + kP)/kI for a PID."""
    if isinstance(ctrl, Niasa):
        return ctrl.tau_d * (sigma_true + ctrl.pid.kp) / (ctrl.pid.kp + sigma_model)
    return (sigma_true + ctrl.kp) / ctrl.ki


def run(ctx: Context) -> Section:
    s = Section(10, "The effective time constant: theory against fitted settling tails")
    quiet = ctx.stage.without_noise()
    pid = ctx.factory
    ctrls = {
        "PID": pid,
        "PID+NIASA σ̂=4": ctx.niasa(pid, 4e6),
        "PID+NIASA σ̂=8": ctx.niasa(pid, 8e6),
    }
    move = point_to_point(5e-3, 1.0)
    rows = []
    results = []
    fig, ax = new_figure()
    for sigma in (4.5e6, 8.66e6, 13e6):
        stage = quiet.replace(friction=Dahl(sigma, 0.64))
        for name, ctrl in ctrls.items():
            duration = 3.0 if name == "PID" else 0.8
            tr = simulate(stage, ctrl, move, duration, seed=ctx.seed)
            tau_fit, win = tail_fit(tr)
            x = tr.position[win]
            s_true = local_slope(x, tr.friction[win])
            s_model = (
                local_slope(tr.measured[win], tr.friction_model[win])
                if isinstance(ctrl, Niasa)
                else 0.0
            )
            tau_local = theory(ctrl, s_true, s_model)
            tau_nominal = theory(ctrl, sigma, ctrl.sigma_hat if isinstance(ctrl, Niasa) else 0.0)
            rel = 100 * (tau_fit / tau_local - 1)
            rows.append(
                [
                    f"{sigma / 1e6:.2f}",
                    name,
                    f"{tau_fit * 1e3:.2f}",
                    f"{tau_local * 1e3:.2f}",
                    f"{rel:+.1f}",
                    f"{tau_nominal * 1e3:.2f}",
                    f"{s_true / 1e6:.2f}",
                    f"{s_model / 1e6:.2f}",
                ]
            )
            results.append(
                {
                    "sigma": sigma,
                    "controller": name,
                    "tau_fit_s": tau_fit,
                    "tau_theory_local_s": tau_local,
                    "tau_theory_nominal_s": tau_nominal,
                    "sigma_local": s_true,
                    "sigma_hat_local": s_model,
                }
            )
            if sigma == 8.66e6:
                keep = tr.t >= tr.move_end
                ax.semilogy(
                    tr.t[keep] - tr.move_end,
                    np.abs(tr.reference - tr.position)[keep] * 1e9,
                    lw=0.8,
                    label=name,
                )
    ax.set_xlim(0, 1.5)
    ax.set_ylim(1e-2, 1e4)
    ax.set_xlabel("time after the move [s]")
    ax.set_ylabel("|position error| [nm]")
    ax.set_title("Settling tails, σ = 8.66 N/µm, noise off")
    ax.grid(True, alpha=0.3, which="both")
    ax.legend(fontsize=8)
    s.figures.append(
        save(fig, ctx, "fig_tau_tails.png", "Settling tails on a log scale (noise off)")
    )
    s.tables.append(
        Table(
            "Tail time constants [ms]: fitted (ln|e| between 100 nm and 5 nm after the last "
            "reversal) against the inertia-free law with the local slopes σ′, σ̂′ measured over "
            "the same window, and with the nominal slopes σ, σ̂",
            [
                "σ [N/µm]",
                "controller",
                "fitted",
                "theory (local)",
                "fit vs theory [%]",
                "theory (nominal)",
                "σ′ [N/µm]",
                "σ̂′ [N/µm]",
            ],
            rows,
        )
    )
    s.text = [
        "With inertia negligible near the target, the error decays as exp(−t/τ) with "
        "τ = τ_d (σ′ + kP)/(kP + σ̂′) under NIASA and τ = (σ′ + kP)/kI under the PID alone "
        "(σ′, σ̂′ the local slopes of the true and model friction). Each row is one 5 mm step on "
        "the default stage with its noise off (noise adds micro-reversals that reset the slopes) "
        "and the true σ as given.",
        "Where the fit departs from the local theory by more than a few per cent it is because "
        "the tail is not inertia-free: with σ̂ = 8 N/µm the tail rings at the pre-rolling "
        "resonance sqrt((σ+kP)/m)/2π ≈ 350 Hz and the last monotone stretch is short.",
    ]
    s.results = {"rows": results}
    return s
