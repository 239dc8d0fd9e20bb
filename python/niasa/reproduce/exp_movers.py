"""Section 6's "what moves Experiment 2" table: the second experiment rerun with one mechanism
changed at a time — feedforward gain error, computational delay, loop stiffness (the
derivative-corner range), a jerk-limited profile, a current-loop bandwidth — each a paired
campaign at small counts, so that the report's explanation of Experiment 2's reductions is a
measurement. Nothing here is tuned to the paper: every setting is a plausible value of an
unknown of the real rig, and the note names whichever settings land in the paper's band."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from niasa.campaigns import CampaignResult
from niasa.campaigns.censored import format_reduction
from niasa.profiles import point_to_point
from niasa.reproduce.context import Context
from niasa.reproduce.exp_settling import (
    Setup,
    corner_range,
    run_campaign,
    setup_exp2,
    unsettled_cell,
)
from niasa.reproduce.exp_settling import experiment_2 as campaigns_section
from niasa.reproduce.paper import PAPER
from niasa.reproduce.report import Section, Table

if TYPE_CHECKING:
    import pandas as pd

__all__ = ["Mechanism", "experiment_2", "mechanisms", "table"]

FF_ERRORS = (-0.10, -0.05, -0.02, 0.02, 0.05, 0.10)
"""Relative errors of the acceleration-feedforward gain (the moving mass as the drive knows it)."""

DELAYS = (0, 2)
"""Computational delays [samples] besides the default stage's one, with the gains of delay 1."""

JERK_RAMP = 2e-3
"""Duration of each acceleration ramp of the jerk-limited profile [s]: jerk = accel / ramp."""

CURRENT_BANDWIDTHS = (2000.0, 5000.0)
"""Current-loop bandwidths [Hz] (the default stage's current loop is ideal)."""


@dataclass(frozen=True)
class Mechanism:
    """One row of the table: what was changed, and the campaign's reductions."""

    group: str
    setting: str
    reduction: pd.DataFrame | None
    """:meth:`CampaignResult.reduction` of the campaign (by tolerance); None where the
    setting could not be made (a tuning target out of reach)."""
    inside_at_end: float
    """Share of the base PID's steps inside ±100 nm when the profile ends (settling time 0)."""
    steps: int


def _measure(result: CampaignResult, base: str) -> tuple[pd.DataFrame, float, int]:
    red = result.reduction(base, f"{base}+NIASA", resamples=500)
    at100 = result.settling(base)[:, -1]
    return red, float(np.mean(at100 == 0.0)), int(at100.size)


def mechanisms(ctx: Context) -> list[Mechanism]:
    """Every variant's paired campaign (cached in the context), the default first."""
    if ctx.mechanisms is not None:
        return ctx.mechanisms
    setup = setup_exp2(ctx)
    passes = ctx.counts.mechanism_passes
    base = setup.base

    def run(group: str, setting: str, key: str, **changes: object) -> Mechanism:
        variant = Setup(
            setup.label,
            base,
            changes.get("pid", setup.pid),  # type: ignore[arg-type]
            changes.get("move", setup.move),  # type: ignore[arg-type]
            passes,
            stage=changes.get("stage"),  # type: ignore[arg-type]
        )
        red, inside, steps = _measure(run_campaign(ctx, variant, f"exp2.mech.{key}"), base)
        return Mechanism(group, setting, red, inside, steps)

    rows = [run("default", "as section 6 (interval feedforward, delay 1, ideal current loop)", "d")]
    kaff = setup.pid.kaff
    for e in FF_ERRORS:
        rows.append(
            run(
                "feedforward gain",
                f"kaff {100 * e:+g} % ({kaff * (1 + e):.3g} kg)",
                f"ff{e:+g}",
                pid=setup.pid.replace(kaff=kaff * (1 + e)),
            )
        )
    late = Setup(
        setup.label, base, setup.pid.replace(feedforward_timing="sampled"), setup.move, setup.passes
    )
    red, inside, steps = _measure(run_campaign(ctx, late, "exp2.sampled"), base)
    rows.append(
        Mechanism(
            "feedforward timing", "one sample late (niasa 0.1's sampled form)", red, inside, steps
        )
    )
    for d in DELAYS:
        rows.append(
            run(
                "computational delay",
                f"{d} samples (gains of delay 1)",
                f"delay{d}",
                stage=ctx.stage.replace(delay_samples=d),
            )
        )
    corners = corner_range(ctx)
    for corner in corners["reductions"]:
        if corner == corners["default"]:
            continue
        result = ctx.campaigns[f"exp2.corner.{corner:.0f}"]  # run by corner_range
        red, inside, steps = _measure(result, base)
        rows.append(
            Mechanism(
                "loop stiffness",
                f"derivative corner {corner:.0f} Hz, retuned to 315 Hz / 50°",
                red,
                inside,
                steps,
            )
        )
    for corner in corners["unreachable"]:
        rows.append(
            Mechanism(
                "loop stiffness",
                f"derivative corner {corner:.0f} Hz: 315 Hz / 50° not reachable",
                None,
                float("nan"),
                0,
            )
        )
    jerk = setup.move.accel / JERK_RAMP
    rows.append(
        run(
            "profile",
            f"jerk-limited, {jerk:.3g} m/s³ ({JERK_RAMP * 1e3:g} ms ramps)",
            "jerk",
            move=point_to_point(setup.move.distance, setup.move.accel, jerk=jerk),
        )
    )
    for bw in CURRENT_BANDWIDTHS:
        rows.append(
            run(
                "current loop",
                f"first order, {bw / 1e3:g} kHz",
                f"bw{bw:.0f}",
                stage=ctx.stage.replace(current_bandwidth=bw),
            )
        )
    ctx.mechanisms = rows
    return rows


def _in_band(red: pd.DataFrame) -> np.ndarray:
    """Per tolerance: whether the reduction lies in the paper's Experiment 2 range."""
    lo, hi = PAPER["exp2.reduction_min"].value, PAPER["exp2.reduction_max"].value
    values = red["reduction"].to_numpy()
    return np.isfinite(values) & (values >= lo) & (values <= hi)


def table(ctx: Context) -> tuple[Table, list[str], dict[str, Any]]:
    """The table, the note naming the mechanisms that reach the paper's band, and the results."""
    rows = mechanisms(ctx)
    tols = np.array(list(rows[0].reduction.attrs["tolerances"].values()))  # type: ignore[union-attr]
    lo, hi = PAPER["exp2.reduction_min"].value, PAPER["exp2.reduction_max"].value
    cells = []
    reaching: list[str] = []
    for m in rows:
        if m.reduction is None:
            cells.append([m.group, m.setting, *[""] * (len(tols) + 3)])
            continue
        band = _in_band(m.reduction)
        cells.append(
            [
                m.group,
                m.setting,
                *[format_reduction(r, interval=False) for _, r in m.reduction.iterrows()],
                unsettled_cell(m.reduction),
                f"{100 * m.inside_at_end:.0f} %",
                str(m.steps),
            ]
        )
        if band.any() and m.group != "default":
            inside = [
                f"{format_reduction(r, interval=False)} % at ±{t * 1e9:g} nm"
                for (t, r), hit in zip(
                    zip(
                        m.reduction.attrs["tolerances"].values(),
                        (r for _, r in m.reduction.iterrows()),
                        strict=True,
                    ),
                    band,
                    strict=True,
                )
                if hit
            ]
            reaching.append(f"{m.group}, {m.setting}: " + ", ".join(inside))
    t = Table(
        "What moves Experiment 2: the reduction of the mean settling time by NIASA [%] with "
        "one mechanism changed, each a paired campaign (both controllers on the same steps, "
        "friction draws and noise; the timing and corner rows are the section's own "
        "campaigns), the unsettled steps at each tolerance where there are any (base / NIASA; "
        "≤/≥ mark a reduction that is a bound), the share of the PID's steps inside ±100 nm "
        f"when the profile ends, and the steps per controller; the paper's range is "
        f"{lo:g}–{hi:g} %",
        [
            "mechanism",
            "setting",
            *[f"±{x * 1e9:g} nm" for x in tols],
            "unsettled (base / NIASA)",
            "PID inside ±100 nm at profile end",
            "steps",
        ],
        cells,
    )
    if reaching:
        note = [
            f"Measured, of the mechanisms in the table, these bring reductions into the paper's "
            f"{lo:g}–{hi:g} % at some tolerance: " + "; ".join(reaching) + " (≤/≥/~: a bound, "
            "with unsettled steps). No other row reaches it at any tolerance. None of these "
            "settings is the default stage's: the table says what each unknown of the real rig "
            "would do, not which one the rig had."
        ]
    else:
        note = [
            f"None of the mechanisms in the table brings a reduction into the paper's "
            f"{lo:g}–{hi:g} % at these counts."
        ]
    results = {
        f"{m.group}: {m.setting}": None
        if m.reduction is None
        else {
            "reduction_percent": m.reduction["reduction"].tolist(),
            "bound": m.reduction["bound"].tolist(),
            "unsettled_base": m.reduction["not_settled_base"].tolist(),
            "unsettled_niasa": m.reduction["not_settled_other"].tolist(),
            "inside_100nm_at_profile_end": m.inside_at_end,
            "steps": m.steps,
        }
        for m in rows
    }
    return t, note, results


def experiment_2(ctx: Context) -> Section:
    """Section 6: experiment 2 (:func:`niasa.reproduce.exp_settling.experiment_2`) with its
    measured "what moves Experiment 2" table and the note read off it."""
    s = campaigns_section(ctx)
    t, note, results = table(ctx)
    s.tables.append(t)
    s.text += [
        "The last table reruns this experiment with one mechanism the paper leaves open "
        "changed at a time: the feedforward gain (the mass as the drive knows it), its timing, "
        "the computational delay, the loop's stiffness (the derivative-filter corner), a "
        "jerk-limited profile and a current loop of finite bandwidth.",
        *note,
    ]
    s.results["mechanisms"] = results
    return s
