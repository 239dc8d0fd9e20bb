"""Section 12: when the plant is not Dahl — experiments 1 and 2 on LuGre and Maxwell-slip plants.

NIASA keeps its Dahl model (σ̂ = 4 N/µm, fĉ = 0.6 N) while the plant's friction changes family:
the model-mismatch question a user with a real stage asks.
"""

from __future__ import annotations

import numpy as np

from niasa.campaigns.censored import format_reduction
from niasa.errors import ParameterError
from niasa.friction import Dahl, FrictionModel, LuGre, MaxwellSlip
from niasa.metrics import tolerance_label
from niasa.reproduce.context import Context
from niasa.reproduce.exp_settling import (
    RECORD,
    Setup,
    evidence,
    run_campaign,
    setup_exp1,
    setup_exp2,
)
from niasa.reproduce.figures import legend_right, new_figure, save
from niasa.reproduce.report import Figure, Section, Table
from niasa.stage import Stage

__all__ = ["LUGRE_STICTION", "MAXWELL_ELEMENTS", "matched_models", "plants", "run"]

LUGRE_STICTION = 1.5
"""fs / fc of the matched LuGre plant [-] (Canudas de Wit et al.'s example proportions)."""

LUGRE_STRIBECK = 1e-3
"""Stribeck velocity of the matched LuGre plant [m/s] (the same source)."""

MAXWELL_ELEMENTS = 8
"""Elements of the matched Maxwell-slip plant [-]."""


def matched_models(stage: Stage) -> dict[str, FrictionModel]:
    """``stage``'s Dahl friction, and LuGre and Maxwell-slip friction matched to it: LuGre with
    sigma0 = sigma, the same fc, stiction fs = 1.5 fc, Stribeck velocity 1 mm/s, micro-damping
    sqrt(sigma0 m) (bristle damping ratio 0.5) and no extra viscous term; Maxwell-slip with 8
    elements on the Dahl virgin curve (same initial stiffness and saturation force). The plants
    of the report's section 12 and of ``niasa shootout``."""
    dahl = stage.friction
    if not isinstance(dahl, Dahl):
        raise ParameterError(
            f"invalid stage: its friction must be a Dahl model (the nominal plant), not {dahl!r}",
            "stage",
        )
    lugre = LuGre(
        dahl.sigma,
        float(np.sqrt(dahl.sigma * stage.mass)),
        0.0,
        dahl.fc,
        LUGRE_STICTION * dahl.fc,
        LUGRE_STRIBECK,
    )
    return {
        "Dahl": dahl,
        "LuGre": lugre,
        "Maxwell-slip": MaxwellSlip.matching(dahl, elements=MAXWELL_ELEMENTS),
    }


def plants(ctx: Context) -> dict[str, Stage]:
    """The default stage with each of :func:`matched_models` as its friction."""
    return {name: ctx.stage.replace(friction=m) for name, m in matched_models(ctx.stage).items()}


def _campaigns(ctx: Context) -> dict[tuple[str, str], tuple[Setup, str]]:
    """(experiment, plant) → (setup, cache key); the Dahl plant reuses sections 5 and 6."""
    out = {}
    for exp, base in (("exp1", setup_exp1(ctx)), ("exp2", setup_exp2(ctx))):
        for name, stage in plants(ctx).items():
            key = exp if name == "Dahl" else f"{exp}.{name}"
            setup = Setup(base.label, base.base, base.pid, base.move, base.passes, stage=stage)
            out[(exp, name)] = (setup, key)
    return out


def run(ctx: Context) -> Section:
    s = Section("When the plant is not Dahl: experiments 1 and 2 on LuGre and Maxwell-slip")
    names = list(plants(ctx))
    cases = _campaigns(ctx)
    red: dict[tuple[str, str], object] = {}
    means: dict[tuple[str, str], tuple[float, float]] = {}
    unsettled: dict[tuple[str, str], str] = {}
    tails: dict[tuple[str, str], float] = {}
    for (exp, name), (setup, key) in cases.items():
        result = run_campaign(ctx, setup, key)
        other = f"{setup.base}+NIASA"
        red[(exp, name)] = result.reduction(setup.base, other)
        summary = result.summary()
        tol = result.tolerances[0]
        means[(exp, name)] = (
            float(summary.loc[(setup.base, tolerance_label(tol)), "mean"]),
            float(summary.loc[(other, tolerance_label(tol)), "mean"]),
        )
        unsettled[(exp, name)] = (
            f"{int(summary.loc[(setup.base, tolerance_label(tol)), 'unsettled'])} / "
            f"{int(summary.loc[(other, tolerance_label(tol)), 'unsettled'])}"
        )
        tails[(exp, name)] = evidence(ctx, setup, key, setup.base, setup.pid).tail_stiffness
    tols = np.array(list(next(iter(red.values())).attrs["tolerances"].values()))  # type: ignore[attr-defined]

    rows = []
    for j, t in enumerate(tols):
        cells = [f"±{t * 1e9:g} nm"]
        for exp in ("exp1", "exp2"):
            for name in names:
                r = red[(exp, name)].iloc[j]  # type: ignore[attr-defined]
                cells.append(
                    f"{format_reduction(r, interval=False)} ({int(r['not_settled_base'])}/"
                    f"{int(r['not_settled_other'])})"
                )
        rows.append(cells)
    s.tables.append(
        Table(
            "Reduction of the mean settling time by NIASA [%] (paired campaigns, the same "
            "steps, friction draws as scales of each plant and noise; restricted means, ≤/≥: a "
            "bound) with the unsettled steps (base / NIASA) in brackets",
            ["tolerance"] + [f"{e} {n} (unsettled)" for e in ("exp. 1", "exp. 2") for n in names],
            rows,
        )
    )

    # The measured reason: the plant's effective stiffness in the PID's final approach, and the
    # inertia-free law at that stiffness (PID (σ′+kP)/kI, NIASA τ_d(σ′+kP)/(kP+σ̂)).
    law_rows = []
    for exp, setup_fn in (("exp1", setup_exp1), ("exp2", setup_exp2)):
        pid = setup_fn(ctx).pid
        for name in names:
            sig = tails[(exp, name)]
            tau_pid = (sig + pid.kp) / pid.ki
            tau_niasa = 0.01 * (sig + pid.kp) / (pid.kp + 4e6)
            m_pid, m_niasa = means[(exp, name)]
            law_rows.append(
                [
                    f"exp. {exp[-1]}",
                    name,
                    f"{sig / 1e6:.2f}",
                    f"{tau_pid * 1e3:.0f}",
                    f"{tau_niasa * 1e3:.1f}",
                    f"{m_pid * 1e3:.0f} / {m_niasa * 1e3:.0f}",
                    unsettled[(exp, name)],
                    format_reduction(
                        red[(exp, name)].iloc[0],  # type: ignore[attr-defined]
                        interval=False,
                    ),
                ]
            )
    s.tables.append(
        Table(
            "Why the reductions differ, measured: the friction's effective stiffness σ′ in the "
            "end of the PID's final approach (±10 → ±3 nm, least-squares dF/dx over re-simulated "
            "steps), "
            "the inertia-free tail law at that σ′, and the ±3 nm means the campaigns measured",
            [
                "experiment",
                "plant",
                "σ′ [N/µm]",
                "law τ, PID [ms]",
                "law τ, NIASA [ms]",
                "±3 nm mean, PID / NIASA [ms]",
                "±3 nm unsettled, PID / NIASA",
                "measured reduction at ±3 nm [%]",
            ],
            law_rows,
        )
    )
    s.figures.append(_figure(ctx, red, names, tols))

    def delta(exp: str, name: str, j: int) -> str:
        a = red[(exp, name)]["reduction"].iloc[j]  # type: ignore[index]
        b = red[(exp, "Dahl")]["reduction"].iloc[j]  # type: ignore[index]
        d = float(a - b)
        return f"{d:+.0f} pp" if np.isfinite(d) else "n/a (a mean of 0 ms)"

    lines = []
    for name in names[1:]:
        parts = []
        for exp in ("exp1", "exp2"):
            m_pid, m_dahl = means[(exp, name)][0], means[(exp, "Dahl")][0]
            parts.append(
                f"experiment {exp[-1]}: {delta(exp, name, 0)} at ±3 nm and "
                f"{delta(exp, name, len(tols) - 1)} at ±100 nm against Dahl; at the end of the "
                f"PID's final approach the contact shows σ′ = {tails[(exp, name)] / 1e6:.2f} "
                f"N/µm (Dahl: {tails[(exp, 'Dahl')] / 1e6:.2f}), and the PID's own ±3 nm mean "
                f"is {m_pid * 1e3:.0f} ms against {m_dahl * 1e3:.0f} ms on Dahl — the creep "
                "NIASA shortens is " + ("longer" if m_pid > m_dahl else "shorter") + " there"
            )
        lines.append(f"{name}: " + "; ".join(parts) + ".")
    s.text = [
        "Experiments 1 and 2 rerun, paired and with the same counts as sections 5 and 6, on two "
        "plants whose friction is not Dahl while NIASA keeps its Dahl model (σ̂ = 4 N/µm, "
        "fĉ = 0.6 N): LuGre (`niasa.LuGre`, σ0 = σ, fc as Dahl, stiction fs = "
        f"{LUGRE_STICTION:g} fc, Stribeck velocity {LUGRE_STRIBECK * 1e3:g} mm/s, micro-damping "
        "sqrt(σ0 m)) and Maxwell-slip (`niasa.MaxwellSlip.matching`, "
        f"{MAXWELL_ELEMENTS} elements on Dahl's virgin curve). Table 2's spread varies every "
        f"plant the same way, as scales of stiffness and force level; {RECORD:g} s of record.",
        *lines,
        "The second table carries the measured reason. The inertia-free law makes the PID's "
        "creep (σ′ + kP)/kI proportional to the contact stiffness at the end of the approach, "
        "and NIASA's τ_d(σ′ + kP)/(kP + σ̂) with it (their ratio, hence the law's reduction, "
        "does not depend on σ′): where the plant's contact is less stiff at the end of the "
        "approach than Dahl's, the PID creeps less and there is less for NIASA to cut; where it "
        "is stiffer, more. The campaigns' ±3 nm means beside it show how far that holds.",
    ]
    s.results = {
        "reduction_percent": {
            f"{exp} {name}": red[(exp, name)]["reduction"].tolist()  # type: ignore[index]
            for exp in ("exp1", "exp2")
            for name in names
        },
        "tail_stiffness_N_per_m": {f"{e} {n}": v for (e, n), v in tails.items()},
        "tolerances_m": tols.tolist(),
    }
    return s


def _figure(
    ctx: Context, red: dict[tuple[str, str], object], names: list[str], tols: np.ndarray
) -> Figure:
    fig, axes = new_figure(1, 2, figsize=(11.0, 4.0), sharey=True)
    for ax, exp, title in zip(
        axes, ("exp1", "exp2"), ("experiment 1", "experiment 2"), strict=True
    ):
        for k, name in enumerate(names):
            r = red[(exp, name)]
            x = tols * 1e9
            ax.plot(x, r["reduction"], "o-", color=f"C{k}", label=name)  # type: ignore[index]
            ax.fill_between(
                x,
                r["ci_low"],  # type: ignore[index]
                r["ci_high"],  # type: ignore[index]
                color=f"C{k}",
                alpha=0.2,
                lw=0,
            )
        ax.set_xscale("log")
        ax.set_xticks(x, [f"{v:g}" for v in x])
        ax.set_xlabel("settling tolerance [± nm]")
        ax.set_title(f"{title}: reduction by NIASA (Dahl model)")
        ax.grid(True, alpha=0.3)
    axes[0].set_ylabel("reduction of the mean settling time [%]")
    legend_right(axes[1])
    return save(
        fig,
        ctx,
        "fig_plants_reduction.png",
        "NIASA's reduction on Dahl, LuGre and Maxwell-slip plants (95 % bootstrap bands)",
    )
