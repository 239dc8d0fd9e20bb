"""Section 15: robustness and tuning — NIASA's σ̂/σ × τ_d map with its measured stability
boundary, every law tuned with one budget and judged out of sample, and the bound of perfect
compensation."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from niasa.campaigns import StepPattern, campaign, sweep, tune
from niasa.campaigns.censored import format_time
from niasa.campaigns.constraints import prerolling_radius
from niasa.campaigns.laws import tunable
from niasa.campaigns.outcome import OUTCOMES, UNSTABLE
from niasa.campaigns.sweep import exploring
from niasa.control.niasa import _paper_fractions
from niasa.metrics import tolerance_label
from niasa.reproduce.context import Context
from niasa.reproduce.exp_drift import plants as all_plants
from niasa.reproduce.exp_settling import setup_exp1, setup_exp2
from niasa.reproduce.figures import new_figure, save
from niasa.reproduce.report import Section, Table
from niasa.variation import FixedFriction

__all__ = ["Sizes", "run"]

RECORD = 1.0
"""Record after each move of this section [s] (the issue's maps and tunings: 1 s)."""

SHOWN = (3e-9, 10e-9, 100e-9)
"""Tolerances of the shoot-out table [m]."""

MAP_TOLERANCES = (3e-9, 10e-9)
"""Tolerances of the maps [m]; the outcome classes are read at the first."""

CONSTRAINTS = ("sliding_margin", "prerolling")
"""What every tuned candidate must meet before a campaign is spent on it (see
:mod:`niasa.campaigns.constraints`)."""

SHOOTOUT_PLANTS = ("Dahl", "LuGre", "Maxwell-slip")
"""The default plants of the fair shoot-out (section 12's)."""

PAPER_NIASA = "PID+NIASA (paper setting)"
"""NIASA at the paper's σ̂ = 4 N/µm, fĉ = 0.6 N, τ_d = 10 ms, validated beside the tuned laws."""


@dataclass(frozen=True)
class Sizes:
    """Sizes of the section: the map grid and steps, the tuning budget and campaigns."""

    grid: tuple[int, int]
    """σ̂/σ × τ_d points of the Dahl map."""
    other_grid: tuple[int, int]
    """σ̂/σ × τ_d points of the maps on the other plants."""
    map_passes: int
    budget: int
    training: StepPattern
    validation: StepPattern
    stress: bool
    flexible: tuple[str, ...]
    """The experiments run on the flexible stage (Dahl plant; all plants in the full run)."""
    batch: int
    """Candidates per training campaign (quick: the whole budget, TPE's random start-up)."""

    @classmethod
    def of(cls, ctx: Context) -> Sizes:
        if ctx.quick:
            return cls(
                (7, 5),
                (4, 3),
                1,
                8,
                StepPattern(2, 2, 2),
                StepPattern(5, 5, 2),
                False,
                ("exp1",),
                8,
            )
        return cls(
            (16, 12),
            (16, 12),
            10,
            40,
            StepPattern(5, 5, 2),
            StepPattern(5, 5, 25),
            True,
            ("exp1", "exp2"),
            4,
        )


def _map(ctx: Context, shape: tuple[int, int], passes: int, stage: Any, setup: Any) -> Any:
    """NIASA's σ̂/σ × τ_d map on ``stage`` (fĉ at the paper's fraction), plant σ drawn from
    Table 2's relative spread."""
    law = tunable(stage, setup.pid)["PID+NIASA"]
    fc = law.default["fc_ratio"]

    def build(sigma_ratio: float, tau_d: float) -> tuple[Any, Any]:
        return stage, law.make(sigma_ratio=sigma_ratio, fc_ratio=fc, tau_d=tau_d)

    grid = {
        "sigma_ratio": np.round(np.geomspace(0.1, 4.0, shape[0]), 4),
        "tau_d": np.round(np.geomspace(2e-3, 50e-3, shape[1]), 5),
    }
    res = sweep(
        build,
        grid,
        setup.move,
        StepPattern(5, 5, passes),
        tolerances=MAP_TOLERANCES,
        seed=ctx.seed,
        record=RECORD,
        workers=ctx.workers,
        progress=ctx.progress,
    )
    res.table["prerolling_radius"] = [
        prerolling_radius(stage, build(r, t)[1])
        for r, t in zip(res.table["sigma_ratio"], res.table["tau_d"], strict=True)
    ]
    return res


def _boundary(table: Any) -> dict[float, float]:
    """Per τ_d, the smallest σ̂/σ whose outcome is a limit cycle or divergence (inf: none)."""
    out = {}
    for tau, rows in table.groupby("tau_d"):
        bad = rows[rows["outcome"].isin(sorted(UNSTABLE))]["sigma_ratio"]
        out[float(tau)] = float(bad.min()) if len(bad) else float("inf")
    return out


def _linear_boundary(table: Any) -> dict[float, float]:
    """Per τ_d, the smallest σ̂/σ whose pre-rolling linearisation is unstable (inf: none)."""
    out = {}
    for tau, rows in table.groupby("tau_d"):
        bad = rows[rows["prerolling_radius"] >= 1.0]["sigma_ratio"]
        out[float(tau)] = float(bad.min()) if len(bad) else float("inf")
    return out


def _ratio(x: float) -> str:
    return "none ≤ 4" if not np.isfinite(x) else f"{x:.3g}"


def _map_section(ctx: Context, sizes: Sizes, s: Section, results: dict[str, Any]) -> None:
    setup = setup_exp1(ctx)
    plants = all_plants(ctx)
    rows, claims = [], []
    for name, stage in plants.items():
        shape = sizes.grid if name == "Dahl" else sizes.other_grid
        res = _map(ctx, shape, sizes.map_passes, stage, setup)
        t = res.table
        counts = t["outcome"].value_counts().to_dict()
        measured, linear = _boundary(t), _linear_boundary(t)
        below = t[(t["sigma_ratio"] < 1.0) & t["outcome"].isin(sorted(UNSTABLE))]
        claims.append((name, len(below), int((t["sigma_ratio"] < 1.0).sum()), measured))
        best = t.loc[t["mean_3nm"].idxmin()]
        rows.append(
            [
                name,
                ", ".join(f"{k} {counts[k]}" for k in OUTCOMES if k in counts),
                "; ".join(f"{tau * 1e3:.3g} ms: {_ratio(r)}" for tau, r in measured.items()),
                "; ".join(f"{tau * 1e3:.3g} ms: {_ratio(r)}" for tau, r in linear.items()),
                f"{best['sigma_ratio']:.3g} / {best['tau_d'] * 1e3:.3g} ms: "
                f"{format_time(best['mean_3nm'])} / {format_time(best['p95_3nm'])}",
            ]
        )
        results[f"map.{name}"] = t.to_dict(orient="list")
        if name == "Dahl":
            s.figures.append(_map_figure(ctx, res))
    s.tables.append(
        Table(
            f"NIASA maps (experiment 1's factory PID and move, fĉ at the paper's fraction, plant "
            f"σ and fc drawn per step from Table 2's relative spread, {10 * sizes.map_passes} "
            f"paired steps per point, {RECORD:g} s record; σ̂/σ × τ_d points: {sizes.grid[0]} × "
            f"{sizes.grid[1]} on Dahl, {sizes.other_grid[0]} × {sizes.other_grid[1]} on the "
            "others): outcome classes at ±3 nm, the "
            "measured stability boundary (smallest σ̂/σ with a limit cycle or divergence, per "
            "τ_d), the pre-rolling linearisation's boundary (smallest σ̂/σ with a pole outside "
            "the unit circle: every pole for an oscillation's contact stiffness in [0, σ], the "
            "real ones for a one-sided stiffness in [0, 2σ]), and the best point's mean / "
            "p95 at ±3 nm [ms]",
            ["plant", "outcomes", "measured boundary σ̂/σ", "linear boundary σ̂/σ", "best point"],
            rows,
        )
    )
    lines = []
    for name, n_bad, n_below, measured in claims:
        near = min(measured, key=lambda tau: abs(tau - 0.01))
        unstable_taus = sorted(tau for tau, r in measured.items() if np.isfinite(r) and r < 1.0)
        text = (
            f"{name}: {n_bad} of the {n_below} points with σ̂ < σ end in a limit cycle or "
            f"divergence; at τ_d = {near * 1e3:.3g} ms (nearest the paper's 10 ms) the first "
            f"unstable σ̂/σ is {_ratio(measured[near])}"
        )
        if unstable_taus:
            text += (
                ", and the claim fails at τ_d = "
                + ", ".join(f"{t * 1e3:.3g}" for t in unstable_taus)
                + " ms"
            )
        lines.append(text + ".")
    s.text.append(
        "The paper's guidance: \"stability is assured when σ is taken to be less than the "
        'identified value" (σ̂/σ < 1), with no condition on τ_d. Measured on the maps: '
        + " ".join(lines)
    )
    pid = setup.pid
    law = tunable(ctx.stage, pid)["PID+NIASA"]
    paper = prerolling_radius(ctx.stage, law.make(**law.default))
    plain = prerolling_radius(ctx.stage, pid)
    s.text.append(
        "The pre-rolling linearisation (niasa-core's discrete loop, the friction as a spring, "
        "NIASA's integral gain ki + ŝ/τ_d): an oscillation about any friction state sees the "
        "mean of the slopes moving on and back, exactly σ for the Dahl model (its describing "
        "function), so every pole is checked for k in [0, σ]; the one-sided slope up to 2σ "
        "right after a reversal acts only on a motion in one direction, so only the real poles "
        f"are checked there. Largest pole radius: {plain:.5f} for the factory PID alone and "
        f"{paper:.5f} at the paper's setting (both stable); a two-sided spring at 2σ would "
        "have put the paper's setting outside the unit circle. The tunings below impose it "
        "beside the sliding-loop phase margin. It is a linear, necessary condition: the "
        "measured boundary column shows where the simulated stage hunts although it holds."
    )


def _map_figure(ctx: Context, res: Any) -> Any:
    fig, ax = new_figure()
    res.plot("sigma_ratio", "tau_d", "mean_3nm", ax=ax)
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.axvline(1.0, color="white", ls="--", lw=1)
    ax.set_xlabel("σ̂/σ [-] (dashed: the paper's limit σ̂ = σ)")
    ax.set_ylabel("τ_d [s]")
    ax.set_title("PID+NIASA on Dahl: mean settling at ±3 nm [s]")
    return save(
        fig,
        ctx,
        "fig_robustness_map.png",
        "NIASA's σ̂/σ × τ_d map on the Dahl plant: mean settling time at ±3 nm, the measured "
        "stability boundary (red) and the points with a limit cycle or divergence (×)",
    )


def _cell(summary: Any, name: str, tol: float) -> str:
    t = summary.loc[(name, tolerance_label(tol))]
    return f"{format_time(t['mean'], bound=t['lower_bound'])} / {int(t['unsettled'])}"


def _shootout(ctx: Context, sizes: Sizes, s: Section, results: dict[str, Any]) -> None:
    plants = {k: v for k, v in all_plants(ctx).items() if k in SHOOTOUT_PLANTS}
    stages = {"rigid": plants}
    from niasa.stage import Stage

    flex = Stage.als130h_flexible()
    full = len(sizes.flexible) == 2
    stages["flexible"] = {
        k: flex.replace(friction=v.friction) for k, v in plants.items() if full or k == "Dahl"
    }
    rows, tuned_rows, paper_rows, stress_rows = [], [], [], []
    captured: dict[str, list[float]] = {}
    for exp, setup_of in (("exp1", setup_exp1), ("exp2", setup_exp2)):
        setup = setup_of(ctx)
        for kind, group in stages.items():
            if kind == "flexible" and exp not in sizes.flexible:
                continue
            base = setup.pid if kind == "rigid" else None
            for plant, stage in group.items():
                pid = base if base is not None else _flexible_pid(stage, exp)
                laws = tunable(stage, pid)
                ctrls, best = {}, {}
                for name, law in laws.items():
                    if not law.space:
                        ctrls[name] = law.make()
                        continue
                    res = tune(
                        lambda law=law, stage=stage, **p: (stage, law.make(**p)),
                        law.space,
                        setup.move,
                        sizes.training,
                        objective="mean",
                        tolerance=3e-9,
                        budget=sizes.budget,
                        constraints=CONSTRAINTS,
                        seed=ctx.seed,
                        validation_seed=ctx.seed + 1,
                        validate=False,
                        batch=sizes.batch,
                        record=RECORD,
                        workers=ctx.workers,
                        progress=False,
                    )
                    best[name] = res.best
                    ctrls[name] = law.make(**res.best)
                    tuned_rows.append(
                        [
                            f"{exp}, {kind}, {plant}",
                            name,
                            ", ".join(f"{k} {x:.3g}" for k, x in res.best.items()),
                            str(int((~res.history["feasible"]).sum())),
                        ]
                    )
                # Every law, tuned, on the same validation draws (with NIASA at the paper's
                # setting beside them); and the bound.
                paper = laws["PID+NIASA"]
                val = _validation(
                    ctx, sizes, stage, {**ctrls, PAPER_NIASA: paper.make(**paper.default)}, setup
                )
                bound = _validation(
                    ctx,
                    sizes,
                    stage.replace(friction=None),
                    {"perfect compensation": pid},
                    setup,
                    FixedFriction(),
                )
                summ, bsum = val.summary(), bound.summary()
                paper_rows.append(
                    [
                        f"{exp}, {kind}, {plant}",
                        ", ".join(f"{k} {x:.3g}" for k, x in best["PID+NIASA"].items()),
                        *[_cell(summ, "PID+NIASA", tol) for tol in SHOWN],
                        *[_cell(summ, PAPER_NIASA, tol) for tol in SHOWN],
                    ]
                )
                lab = tolerance_label(SHOWN[0])
                b3 = float(bsum.loc[("perfect compensation", lab), "mean"])
                p3 = float(summ.loc[("PID", lab), "mean"])
                wins = min(ctrls, key=lambda n: summ.loc[(n, lab), "mean"])
                for name in ctrls:
                    m3 = float(summ.loc[(name, lab), "mean"])
                    share = (p3 - m3) / (p3 - b3) if p3 > b3 else float("nan")
                    captured.setdefault(name, []).append(share)
                    rows.append(
                        [
                            f"{exp}, {kind}, {plant}",
                            name + (" (best)" if name == wins else ""),
                            *[_cell(summ, name, tol) for tol in SHOWN],
                            f"{100 * share:.0f} %" if np.isfinite(share) else "n/a",
                        ]
                    )
                rows.append(
                    [
                        f"{exp}, {kind}, {plant}",
                        "bound: perfect compensation",
                        *[_cell(bsum, "perfect compensation", tol) for tol in SHOWN],
                        "100 %",
                    ]
                )
                results[f"shootout.{exp}.{kind}.{plant}"] = {
                    "best": best,
                    "summary": summ.reset_index().to_dict(orient="list"),
                    "bound": bsum.reset_index().to_dict(orient="list"),
                }
                if sizes.stress and exp == "exp1" and kind == "rigid" and plant == "Dahl":
                    stress_rows += _stress(ctx, sizes, stage, ctrls, setup)
    steps = sizes.validation.steps
    s.tables.append(
        Table(
            f"The fair shoot-out: every law tuned with the same budget ({sizes.budget} trials, "
            f"objective the restricted mean at ±3 nm over {sizes.training.steps} training "
            f"steps, constraints {', '.join(CONSTRAINTS)}), then validated on {steps} steps of "
            f"fresh draws and noise (seed {ctx.seed + 1}): mean settling [ms] / unsettled "
            f"steps at ±3, ±10, ±100 nm ({RECORD:g} s record; ≥: a lower bound), and the share "
            "of the achievable improvement at ±3 nm each law captures, (PID − law) / (PID − "
            "bound), the bound being the friction-free loop with the same base PID and noise",
            ["case", "law", "±3 nm", "±10 nm", "±100 nm", "captured at ±3 nm"],
            rows,
        )
    )
    s.tables.append(
        Table(
            "Tuned parameters per law and case (rejected: candidates the constraints refused "
            "before any campaign)",
            ["case", "law", "tuned parameters", "rejected"],
            tuned_rows,
        )
    )
    s.tables.append(
        Table(
            "NIASA tuned against the paper's setting (σ̂ = 4 N/µm, fĉ = 0.6 N, τ_d = 10 ms), out "
            "of sample: validation mean [ms] / unsettled steps at ±3, ±10, ±100 nm",
            [
                "case",
                "tuned",
                "tuned ±3",
                "tuned ±10",
                "tuned ±100",
                "paper ±3",
                "paper ±10",
                "paper ±100",
            ],
            paper_rows,
        )
    )
    if stress_rows:
        s.tables.append(
            Table(
                "Stress (experiment 1, rigid, Dahl; the laws as tuned on the nominal plant): "
                "validation mean at ±3 nm [ms] / unsettled steps",
                ["stress", *sorted({r[1] for r in stress_rows})],
                _pivot(stress_rows),
            )
        )
    over = sorted({n for n, v in captured.items() if np.nanmax(v, initial=-np.inf) > 1.0})
    if over:
        s.text.append(
            "The friction-free loop with the base PID is not a bound for every law: "
            + ", ".join(over)
            + " settle faster than it in some cases (a share above 100 %) — they change the "
            "loop's own gains (NIASA raises the integral gain in pre-rolling), which the "
            "friction-free base loop does not have."
        )
    s.text.append(
        "Each law's mean share of the achievable improvement at ±3 nm over the cases: "
        + "; ".join(
            f"{name} {100 * np.nanmean(v):.0f} %"
            for name, v in captured.items()
            if np.isfinite(v).any()
        )
        + ". Not in this shoot-out: the shaped reference of section 13 (a rule for the "
        "trajectory, not a control law: its move is longer and its times carry that offset, "
        "which a tuning's one training move cannot express); section 13 compares it at its "
        "rule."
    )


def _validation(
    ctx: Context, sizes: Sizes, stage: Any, ctrls: dict, setup: Any, friction: Any = None
) -> Any:
    """The campaign of ``ctrls`` on ``stage`` over the validation draws and noise (seed + 1:
    disjoint from every tuning's training seed), the shown tolerances and the record."""
    with exploring():
        return campaign(
            stage,
            ctrls,
            setup.move,
            sizes.validation,
            friction,
            tolerances=SHOWN,
            seed=ctx.seed + 1,
            record=RECORD,
            workers=ctx.workers,
            progress=False,
        )


def _flexible_pid(stage: Any, exp: str) -> Any:
    from niasa import tunings

    return tunings.factory(stage) if exp == "exp1" else tunings.high_performance(stage)


def _stress(ctx: Context, sizes: Sizes, stage: Any, ctrls: dict, setup: Any) -> list[list[str]]:
    """The tuned laws on mismatched and noisier plants (validation draws)."""
    from niasa.friction import Dahl

    dahl = stage.friction
    cases = {
        f"σ̂/σ × {m:g} (plant σ / {m:g})": stage.replace(
            friction=Dahl(dahl.sigma / m, dahl.fc, dahl.shape)
        )
        for m in (0.5, 1.5)
    }
    cases.update(
        {f"sensor noise {n * 1e9:g} nm": stage.replace(sensor_noise=n) for n in (0, 0.44e-9, 1e-9)}
    )
    rows = []
    for label, plant in cases.items():
        summ = _validation(ctx, sizes, plant, ctrls, setup).summary()
        rows += [[label, name, _cell(summ, name, SHOWN[0])] for name in ctrls]
    return rows


def _pivot(rows: list[list[str]]) -> list[list[str]]:
    names = sorted({r[1] for r in rows})
    out = []
    for label in dict.fromkeys(r[0] for r in rows):
        cells = {r[1]: r[2] for r in rows if r[0] == label}
        out.append([label, *[cells.get(n, "") for n in names]])
    return out


def run(ctx: Context) -> Section:
    s = Section("Robustness and tuning")
    sizes = Sizes.of(ctx)
    results: dict[str, Any] = {}
    frac, fc_frac = _paper_fractions()
    s.text.append(
        "Where each law stays stable, where it settles fastest, and each law at its best, tuned "
        "the same way and judged on draws it was not tuned on (`niasa.sweep`, `niasa.tune`). "
        f"Every point of a map is a paired campaign (the same draws and noise at every point); "
        "its outcome class is read from the records: settled, slow (some steps unsettled in "
        "the record), limit cycle (a sustained periodic oscillation beyond ±3 nm, from the "
        "error record's autocorrelation and amplitude) or diverged. The paper's setting is "
        f"σ̂/σ = {frac:.3g}, fĉ/fc = {fc_frac:.3g}, τ_d = 10 ms."
    )
    import time

    t0 = time.perf_counter()
    _map_section(ctx, sizes, s, results)
    t1 = time.perf_counter()
    _shootout(ctx, sizes, s, results)
    results["seconds"] = {"maps": t1 - t0, "shootout": time.perf_counter() - t1}
    if not sizes.stress:
        s.text.append(
            f"Quick mode: coarse maps, a budget of {sizes.budget} trials (within TPE's random "
            "start-up of 10: a seeded random search, the same candidates for every case), "
            "the flexible stage on the Dahl plant in experiment 1 only and no stress campaigns "
            "(model mismatch, sensor noise); the full run has them."
        )
    s.results = results
    return s
