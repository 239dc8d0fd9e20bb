"""Section 14: does the friction model hold its force? The force held after a move, for every
friction model and noise, and experiment 1 on Dahl against drift-free plants.

Dahl and LuGre have no closed minor loops, so any small oscillation walks their state (Dupont,
Hayward, Armstrong, Altpeter, IEEE TAC 47(5), 2002): the friction a stage holds after a move
unloads under the servo's own noise. Maxwell-slip, elastoplastic and generalized Maxwell-slip
close their loops below breakaway and keep it. The second half measures how much of
experiment 1's result on the Dahl plant comes from that drift.
"""

from __future__ import annotations

import numpy as np

from niasa.friction import Elastoplastic, GeneralizedMaxwellSlip, LuGre
from niasa.metrics import tolerance_label
from niasa.reproduce.context import Context
from niasa.reproduce.exp_plants import LUGRE_STICTION, MAXWELL_ELEMENTS
from niasa.reproduce.exp_plants import plants as mismatched_plants
from niasa.reproduce.exp_settling import RECORD, Setup, run_campaign, setup_exp1
from niasa.reproduce.report import Section, Table
from niasa.simulation import simulate
from niasa.stage import Stage

__all__ = ["HOLD_TIMES", "SEEDS", "TOLERANCES", "held_forces", "plants", "run"]

HOLD_TIMES = (0.5, 1.0, 2.0, 3.0)
"""Times after the end of the move at which the held friction is read [s]."""

SEEDS = 5
"""Noise seeds per drift-table cell (one step each; the cell is their mean) [-]."""

TOLERANCES = (3e-9, 10e-9, 100e-9)
"""Tolerances of the experiment-1 table [m]."""

GMS_LAG = 1e-3
"""Frictional lag of the GMS plant, ``s(v) / attraction`` at the Coulomb level [s]."""


def plants(ctx: Context) -> dict[str, Stage]:
    """Every friction model on the default stage: section 12's Dahl, LuGre and Maxwell-slip,
    the elastoplastic model matched to Dahl (:meth:`Elastoplastic.matching`: no stiction, no
    micro-damping, the Dahl plant's drift-free counterpart) and the GMS matched to the LuGre
    plant (Maxwell-slip elements on Dahl's virgin curve, LuGre's stiction ratio, Stribeck
    velocity and micro-damping, 1 ms frictional lag: the LuGre plant's drift-free
    counterpart)."""
    base = mismatched_plants(ctx)
    stage, dahl = ctx.stage, ctx.dahl
    lugre = base["LuGre"].friction
    assert isinstance(lugre, LuGre)
    gms = GeneralizedMaxwellSlip.matching(
        dahl,
        MAXWELL_ELEMENTS,
        sigma1=lugre.sigma1,
        vs=lugre.vs,
        fs_ratio=LUGRE_STICTION,
        attraction=dahl.fc / GMS_LAG,
    )
    return {
        **base,
        "Elastoplastic": stage.replace(friction=Elastoplastic.matching(dahl)),
        "GMS": stage.replace(friction=gms),
    }


def held_forces(stage: Stage, ctx: Context, seeds: int = SEEDS) -> np.ndarray:
    """Friction force [N] held at :data:`HOLD_TIMES` after experiment 1's move (factory PID,
    one 5 mm step), the mean over ``seeds`` noise seeds."""
    setup = setup_exp1(ctx)
    duration = setup.move.duration + HOLD_TIMES[-1] + 2 * stage.period
    out = np.zeros(len(HOLD_TIMES))
    for seed in range(seeds):
        tr = simulate(stage, setup.pid, setup.move, duration, seed)
        k = [round((tr.move_end + t) * stage.sample_rate) for t in HOLD_TIMES]
        out += tr.friction[k]
    return out / seeds


def _noises(stage: Stage) -> dict[str, Stage]:
    s, f = stage.sensor_noise, stage.force_noise
    return {
        "noise off": stage.replace(sensor_noise=0.0, force_noise=0.0),
        "sensor noise only": stage.replace(force_noise=0.0),
        "force noise only": stage.replace(sensor_noise=0.0),
        "both noises": stage.replace(sensor_noise=s, force_noise=f),
    }


def _cell(times: np.ndarray) -> str:
    """``mean [ms] (unsettled/n)`` of one tolerance's settling times (NaN: not settled)."""
    n, ok = times.size, times[np.isfinite(times)]
    mean = f"{ok.mean() * 1e3:.0f}" if ok.size else "–"
    return f"{mean} ({n - ok.size}/{n})"


def run(ctx: Context) -> Section:
    s = Section("Does the friction model hold its force? Drift after the move")
    every = plants(ctx)
    drift_rows, drift = [], {}
    for name, stage in every.items():
        for label, noisy in _noises(stage).items():
            f = held_forces(noisy, ctx)
            drift[f"{name}, {label}"] = f.tolist()
            drift_rows.append([name, label, " / ".join(f"{v * 1e3:.0f}" for v in f)])
    s.tables.append(
        Table(
            "Friction held after experiment 1's move (factory PID, one 5 mm step at 1 m/s², "
            f"mean of {SEEDS} noise seeds) at "
            + " / ".join(f"{t:g}" for t in HOLD_TIMES)
            + " s after the move [mN]",
            ["plant", "noise", "held friction [mN]"],
            drift_rows,
        )
    )

    # Experiment 1 (paired PID / PID+NIASA campaigns) on Dahl and the drift-free plants: the
    # first `passes` passes of each plant's campaign (the same steps, draws and noise seeds);
    # the Dahl, Maxwell-slip and LuGre campaigns are sections 5 and 12's (the same cache keys).
    base = setup_exp1(ctx)
    passes = min(base.passes, ctx.counts.shootout_passes)
    names = ["Dahl", "Maxwell-slip", "Elastoplastic", "LuGre", "GMS"]
    rows, means = [], {}
    for name in names:
        key = "exp1" if name == "Dahl" else f"exp1.{name}"
        count = base.passes if name in ("Dahl", "Maxwell-slip", "LuGre") else passes
        setup = Setup(base.label, base.base, base.pid, base.move, count, stage=every[name])
        result = run_campaign(ctx, setup, key)
        for ctrl in (setup.base, f"{setup.base}+NIASA"):
            steps = result.steps[
                (result.steps["controller"] == ctrl) & (result.steps["pass"] < passes)
            ]
            cells = []
            for tol in TOLERANCES:
                col = steps[f"settling_{tolerance_label(tol)}"].to_numpy(dtype=np.float64)
                cells.append(_cell(col))
                ok = col[np.isfinite(col)]
                means[(name, ctrl, tol)] = (
                    float(ok.mean()) if ok.size else float("nan"),
                    int(col.size - ok.size),
                    # Lower bound of the mean with the unsettled steps at the record's end.
                    float(np.where(np.isfinite(col), col, RECORD).mean()),
                )
            rows.append([name, ctrl, *cells])
    s.tables.append(
        Table(
            "Experiment 1 on Dahl and the drift-free plants: mean settling time over the steps "
            f"that settled [ms] (unsettled steps / steps; {RECORD:g} s record; the first "
            f"{passes} passes of 10 steps, the shoot-out's per-plant count)",
            ["plant", "controller", *[f"±{t * 1e9:g} nm" for t in TOLERANCES]],
            rows,
        )
    )

    def share(drifting: str, free: str, ctrl: str) -> str:
        a = means[(drifting, ctrl, TOLERANCES[0])][2]
        b = means[(free, ctrl, TOLERANCES[0])][2]
        return f"{(a - b) / a * 100:+.0f} %"

    pid, both = base.base, f"{base.base}+NIASA"
    shares = [
        f"{free} against {drifting}: {share(drifting, free, pid)} of the {pid}'s and "
        f"{share(drifting, free, both)} of {both}'s ±3 nm mean"
        for drifting, free in (
            ("Dahl", "Maxwell-slip"),
            ("Dahl", "Elastoplastic"),
            ("LuGre", "GMS"),
        )
    ]
    s.text = [
        "Dahl (and LuGre) have no closed minor loops, so they drift under arbitrarily small "
        "oscillation (Dupont, Hayward, Armstrong, Altpeter, IEEE TAC 47(5), 2002). The first "
        "table holds experiment 1's move on every friction model, with the default stage's "
        "noise switched off, on in part and on in full, and reads the friction the contact "
        "still holds after the move. Maxwell-slip, elastoplastic (`niasa.Elastoplastic."
        "matching`: elastic below half the sliding deflection, sigma0 = "
        "0.65 sigma, the Dahl virgin curve within 7 % of fc) and the generalized Maxwell-slip "
        f"(`niasa.GeneralizedMaxwellSlip`, {MAXWELL_ELEMENTS} elements on Dahl's virgin curve "
        f"with LuGre's stiction {LUGRE_STICTION:g} fc, Stribeck velocity and micro-damping) "
        "close their loops below breakaway.",
        "The second table reruns experiment 1 (paired campaigns, the counts and friction "
        "draws of section 5) on those plants; NIASA keeps its Dahl model. The share of a "
        "drifting plant's ±3 nm mean that its drift-free counterpart does not reproduce "
        "(means with unsettled steps counted at the record's end, a lower bound): "
        + "; ".join(shares)
        + ". The counterparts differ from their drifting plant by more than the drift (the "
        "elastoplastic virgin curve by up to 7 % of fc, Maxwell-slip's by 3.5 %), so these "
        "shares bound, rather than isolate, the drift's part.",
    ]
    s.results = {
        "held_friction_N": drift,
        "hold_times_s": list(HOLD_TIMES),
        "exp1": {
            f"{n} {c} {tolerance_label(t)}": {
                "mean_settled_s": v[0],
                "unsettled": v[1],
                "mean_censored_at_record_s": v[2],
            }
            for (n, c, t), v in means.items()
        },
    }
    return s
