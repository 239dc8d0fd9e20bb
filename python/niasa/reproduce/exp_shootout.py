"""Section 13: the shoot-out — NIASA against the other friction compensators and the laws a
practitioner would bring, paired, on five plants (three that drift, two drift-free), on the
rigid and the flexible stage, at each compensator's documented default rule, with the shaped
reference (:data:`SHAPED`) as a second baseline; every time counts from the end of the unshaped
move."""

from __future__ import annotations

from typing import Any

import numpy as np

from niasa.campaigns import ShootoutResult, StepPattern, shootout
from niasa.campaigns.censored import format_reduction, format_time
from niasa.campaigns.shootout import SHAPED, SHAPING_PERIODS, rivals
from niasa.control import Controller, Higs, ImpulsiveControl, Pid
from niasa.friction import FrictionModel
from niasa.metrics import tolerance_label
from niasa.profiles import PointToPoint
from niasa.reproduce.context import Context
from niasa.reproduce.exp_drift import plants as all_plants
from niasa.reproduce.exp_settling import RECORD, setup_exp1, setup_exp2
from niasa.reproduce.figures import save
from niasa.reproduce.report import Figure, Section, Table
from niasa.simulation import simulate
from niasa.stage import ALS130H_FLEXIBLE_MODE, Stage

__all__ = ["SHAPED", "laws", "plant_models", "run", "stages"]

SHOWN = (3e-9, 10e-9, 100e-9)
"""Tolerances of the section's tables [m]."""


EXPERIMENTS = {
    "exp1": "experiment 1 (factory PID, 5 mm at 1 m/s²)",
    "exp2": "experiment 2 (high-performance PID + AFF, 5 mm at 10 m/s²)",
}


def stages(ctx: Context) -> dict[str, Stage]:
    """The rigid default stage and the same stage with the flexible stage's structural mode
    (:data:`niasa.stage.ALS130H_FLEXIBLE_MODE`, as :meth:`Stage.als130h_flexible`)."""
    return {"rigid": ctx.stage, "flexible": ctx.stage.replace(mode=ALS130H_FLEXIBLE_MODE)}


def laws(
    ctx: Context, pid: Pid, move: PointToPoint, stage: Stage | None = None
) -> tuple[dict[str, Controller], dict[str, PointToPoint]]:
    """The section's rows around base ``pid`` on ``stage`` (default the context's):
    :func:`niasa.campaigns.shootout.rivals` (every compensator at its default rule, the models
    they carry the default stage's Dahl (what identification gives), the crossover the base
    PID's on ``stage``'s friction-free loop, and :data:`SHAPED` with its own move)."""
    return rivals(ctx.stage if stage is None else stage, pid, move)


def plant_models(ctx: Context) -> dict[str, FrictionModel]:
    """The shoot-out's plants: section 14's five friction models (Dahl, LuGre, Maxwell-slip,
    and the drift-free elastoplastic and GMS models matched to them), by name."""
    out = {}
    for name, stage in all_plants(ctx).items():
        assert stage.friction is not None  # every plant has a friction model
        out[name] = stage.friction
    return out


def _key(exp: str, stage: str) -> str:
    return exp if stage == "rigid" else f"{exp}.{stage}"


def _run(ctx: Context, exp: str, stage_name: str) -> ShootoutResult:
    key = _key(exp, stage_name)
    if key not in ctx.shootouts:
        setup = setup_exp1(ctx) if exp == "exp1" else setup_exp2(ctx)
        stage = stages(ctx)[stage_name]
        passes = ctx.counts.shootout_stage_passes[list(stages(ctx)).index(stage_name)]
        rows, moves = laws(ctx, setup.pid, setup.move, stage)
        ctx.shootouts[key] = shootout(
            stage,
            rows,
            setup.move,
            plant_models(ctx),
            StepPattern(5, 5, passes),
            seed=ctx.seed,
            record=RECORD,
            moves=moves,
            workers=ctx.workers,
            progress=ctx.progress,
        )
    return ctx.shootouts[key]


DRIVER_PLANTS = ("Dahl", "Elastoplastic")
"""Plants of the measured drivers: the nominal Dahl (its held force drifts away under noise,
section 14) and its drift-free counterpart (the force stays held)."""

IN_POSITION = (10e-9, 0.01)
"""The drivers' in-position test: inside ±10 nm [m] for 10 ms [s]."""


def _drivers(
    ctx: Context,
    rows: dict[str, Controller],
    move: PointToPoint,
    moves: dict[str, PointToPoint],
) -> dict[str, dict[str, Any]]:
    """What drives each law's result, measured on one step of ``move`` (or the law's own in
    ``moves``) per plant of :data:`DRIVER_PLANTS` on the rigid stage (noise on, seed
    ``ctx.seed``), per law and plant: ``after`` the largest error after the end of the law's
    move [m] (the transient left to settle), ``held`` the friction force at the record's end
    [N] (what the law holds once in position), ``integral`` its integral term there [N],
    ``rest`` the rms error over the record's last 0.5 s [m] (where it rests), ``rebound`` the
    largest error after the error has first stayed inside :data:`IN_POSITION` [m] (a kick, a
    hunt, a spring-back; ``inf``: never in position), and ``exits`` how often the error leaves
    ±100 nm after first entering it after the move."""
    plants = all_plants(ctx)
    band, hold = IN_POSITION
    out: dict[str, dict[str, Any]] = {}
    for plant in DRIVER_PLANTS:
        n_hold = int(hold * plants[plant].sample_rate)
        for name, law in rows.items():
            tr = simulate(plants[plant], law, moves.get(name, move), RECORD, seed=ctx.seed)
            after = int(np.searchsorted(tr.t, tr.move_end))
            e = np.abs(tr.error[after:])
            inside = np.convolve(e < band, np.ones(n_hold), "valid") >= n_hold
            first = np.argmax(inside) if inside.any() else None
            tail = tr.error[tr.t >= tr.t[-1] - 0.5]
            near = e < 100e-9
            out.setdefault(name, {})[plant] = {
                "after": float(np.max(e)),
                "held": abs(float(tr.friction[-1])),
                "integral": abs(float(tr.integrator[-1])),
                "rest": float(np.sqrt(np.mean(tail**2))),
                "rebound": np.inf if first is None else float(np.max(e[first:])),
                "exits": int(np.count_nonzero(near[:-1] & ~near[1:])),
            }
    return out


def _driver_text(law: Controller, cases: dict[str, dict[str, Any]]) -> str:
    """One measured sentence on what drives ``law``: its own capacity against the friction it
    holds, where the law has one, then per plant the measured held force, integral, resting
    error and rebound of one step."""
    held = max(c["held"] for c in cases.values())
    text = ""
    if isinstance(law, Higs):
        text = (
            f"its sector caps the integral at k_h·|e| = {law.k_h * 3e-9 * 1e3:.1f} mN at 3 nm "
            f"({law.k_h * law.band * 1e3:.0f} mN at the band's edge, "
            f"{law.band * 1e9:.0f} nm), against up to {held:.2f} N of friction held; "
        )
    elif isinstance(law, ImpulsiveControl):
        text = (
            f"a pulse is {law.stiffness * 1e-8 * 1e3:.0f} mN at 10 nm "
            f"({law.stiffness * law.band * 1e3:.0f} mN at the band's edge) for "
            f"{law.pulse_width * 1e3:.2f} ms, against up to {held:.2f} N of friction held; "
        )
    parts = []
    for plant, c in cases.items():
        rebound = (
            "never in position"
            if not np.isfinite(c["rebound"])
            else f"largest error after 10 ms inside ±10 nm {c['rebound'] * 1e9:.1f} nm"
        )
        parts.append(
            f"on {plant} largest error after the move's end {c['after'] * 1e9:.0f} nm, "
            f"{c['held']:.2f} N of friction held at the record's end, integral "
            f"{c['integral']:.2f} N, resting error {c['rest'] * 1e9:.1f} nm rms, {rebound}, "
            f"{c['exits']} exits from ±100 nm after entering it"
        )
    return text + "; ".join(parts) + " (one step, rigid stage)"


def run(ctx: Context) -> Section:
    s = Section("Shoot-out: NIASA against the other friction compensators")
    verdict_data: dict[str, dict[tuple[str, str], dict[str, Any]]] = {}
    results = {}
    drivers: dict[str, dict[str, Any]] = {}
    for exp, exp_label in EXPERIMENTS.items():
        for stage_name in stages(ctx):
            key = _key(exp, stage_name)
            label = f"{exp_label}, {stage_name} stage"
            res = _run(ctx, exp, stage_name)
            table = res.table()
            red = res.reduction("PID", resamples=500)
            s.tables.append(_table(res, table, red, label, key, verdict_data))
            if stage_name == "rigid":  # the flexible stage's results are in its tables
                s.figures.append(_figure(ctx, res, key, label))
            results[key] = {
                "table": table.reset_index().to_dict(orient="list"),
                "reduction": red.reset_index().to_dict(orient="list"),
                "offsets": res.offsets,
            }
        setup = setup_exp1(ctx) if exp == "exp1" else setup_exp2(ctx)
        rows, moves = laws(ctx, setup.pid, setup.move)
        for name, d in _drivers(ctx, rows, setup.move, moves).items():
            drivers.setdefault(name, {})[exp] = (rows[name], d)
    results["drivers"] = {
        name: {
            exp: {
                plant: {k: (v if np.isfinite(v) else None) for k, v in case.items()}
                for plant, case in d.items()
            }
            for exp, (_, d) in by_exp.items()
        }
        for name, by_exp in drivers.items()
    }
    rigid, flexible = ctx.counts.shootout_stage_passes
    shaped = {
        exp: max(float(results[_key(exp, st)]["offsets"][SHAPED]) for st in stages(ctx))
        for exp in EXPERIMENTS
    }
    s.text = [
        "Every compensator wraps the same base PID (the factory tuning for experiment 1, the "
        "high-performance tuning with acceleration feedforward for experiment 2) and runs on "
        "the same paired steps, friction draws and noise on each plant (`niasa.shootout`): "
        "Dahl, LuGre and Maxwell-slip (which drift under a held force), and the drift-free "
        "elastoplastic model matched to Dahl and GMS matched to LuGre (section 12's plants), "
        "on the rigid stage and on the stage with its 1.2 kHz structural mode (the encoder on "
        "the load). The comparison is at each method's documented default rule (`niasa."
        "compensators.defaults`), each given the model information NIASA gets (the σ̂, fĉ of "
        "`Niasa.for_stage`): friction feedforward with that Dahl model driven by the "
        "measurement; a disturbance observer with the PID's integral dropped (PD + DOB) and "
        "two proper Q stages at 0.5 × the crossover; a reset integrator that resets once per "
        "move inside the pre-rolling length fc/σ; a variable-gain integral at the largest gain "
        "(at most 1 + σ̂/kP, NIASA's peak) that keeps 30° of phase margin on the sliding loop; "
        "dither that moves the free mass 0.25 fc/σ at 1 kHz and fades out over 10 ms; a "
        "nonlinear PID whose integral gain rises to NIASA's peak inside fc/σ; a HIGS integrator "
        "inside fc/σ; a Maxwell-slip friction observer of NIASA's model with gain 1/τ_d; and "
        "impulsive control, pulses of σ̂/2 per metre of error for half the contact period "
        "π√(m/σ̂) inside fc/σ — not at each method's best: tuning them all with one budget is "
        "later work (the fair-tuning issue).",
        f"The baseline {SHAPED} is the base PID on the experiment's move shaped as a practitioner "
        "would (`niasa.campaigns.shootout.shaped_reference`): the same distance and acceleration "
        f"limit, an acceleration ramp and a snap (moving-average) window of {SHAPING_PERIODS:g} "
        "period of the base PID's crossover f_c each (jerk a·f_c, snap 2a·f_c², a stated rule, "
        "not tuned), and the snap feedforward ksff = −kaff T²/12 (0 for the factory PID, which "
        "has no acceleration feedforward). Its move ends later, by up to "
        f"{shaped['exp1'] * 1e3:.1f} ms in experiment 1 and {shaped['exp2'] * 1e3:.1f} ms in "
        "experiment 2, so every time in this section counts from one origin, the end of the "
        "unshaped move (`shootout(moves=...)`): its settling times include the time its move is "
        "still running, its record ends at the same instant as every other row's, and its "
        f"unsettled steps are censored at the same {RECORD:g} s; it runs on the same steps, "
        "friction draws and noise as the other rows.",
        f"{rigid * 10} steps per compensator and plant on the rigid stage, {flexible * 10} on "
        f"the flexible one, {RECORD:g} s of record. The verdicts below are read off the "
        "tables; what drives each law is measured on one re-simulated step on Dahl and on the "
        "drift-free elastoplastic plant per experiment (rigid stage): the friction held and "
        "the integral at the record's end, the resting error, the largest error once in "
        "position (10 ms inside ±10 nm) and the exits from ±100 nm after entering it.",
        *_verdicts(verdict_data, drivers),
    ]
    s.results = results
    return s


def _table(
    res: ShootoutResult,
    table: Any,
    red: Any,
    label: str,
    key: str,
    verdict_data: dict[str, dict[tuple[str, str], dict[str, Any]]],
) -> Table:
    """The section's table of one shoot-out (``table``, ``red``: its statistics and reductions
    against the PID); collects each compensator's reductions in ``verdict_data``."""
    rows = []
    for plant in res.plants:
        pid_ip = table.loc[(plant, "PID", tolerance_label(SHOWN[0])), "in_position_noise"]
        for comp in res.compensators:
            cells = [plant, comp]
            for tol in SHOWN:
                t = table.loc[(plant, comp, tolerance_label(tol))]
                cells.append(
                    f"{format_time(t['mean'], bound=t['lower_bound'])} / "
                    f"{format_time(t['p95'])} / {int(t['unsettled'])}"
                )
            ip = table.loc[(plant, comp, tolerance_label(SHOWN[0])), "in_position_noise"]
            cells.append(f"{ip * 1e9:.2f}" if np.isfinite(ip) else "n/a")
            for tol in SHOWN:
                if comp == "PID":
                    cells.append("—")
                    continue
                r = red.loc[(plant, comp, tolerance_label(tol))]
                cells.append(format_reduction(r))
                case = verdict_data.setdefault(comp, {}).setdefault((key, plant), {})
                case[{SHOWN[0]: "r3", SHOWN[1]: "r10", SHOWN[2]: "r100"}[tol]] = r
                case["noise"] = float(ip / pid_ip) if pid_ip > 0 else float("nan")
                case["offset"] = res.offsets[comp]
            rows.append(cells)
    n = int(red["n"].iloc[0]) if len(red) else 0
    return Table(
        f"{label}: mean / p95 settling time [ms] after the end of the unshaped move / "
        f"unsettled steps (of {n}) at ±3, ±10, ±100 nm — an unsettled step counts at the "
        f"{RECORD:g} s record, so ≥ marks a mean that is a lower bound, p95 is Kaplan–Meier "
        "(> record: not reached) —, in-position noise [nm rms], and the reduction of the mean "
        "against PID [%] over all steps with paired 95 % bootstrap intervals (≤: at most, the "
        "compensator has unsettled steps; ≥: at least, the PID has; ~: both)",
        [
            "plant",
            "compensator",
            "±3 nm: mean / p95 / unsettled",
            "±10 nm: mean / p95 / unsettled",
            "±100 nm: mean / p95 / unsettled",
            "in-position noise",
            "red. ±3 nm",
            "red. ±10 nm",
            "red. ±100 nm",
        ],
        rows,
    )


def _verdicts(
    data: dict[str, dict[tuple[str, str], dict[str, Any]]],
    drivers: dict[str, dict[str, tuple[Controller, dict[str, Any]]]],
) -> list[str]:
    """One measured line per compensator: where it wins and loses most at ±3 nm, its range at
    ±100 nm, its unsettled steps and in-position noise against the PID's (a reduction that is a
    bound, one arm having unsettled steps, is printed as one), and what drives it
    (:func:`_drivers`)."""

    def where(key: str) -> str:
        exp, _, stage = key.partition(".")
        return f"experiment {exp[-1]}, {stage or 'rigid'} stage"

    lines = []
    for comp, cases in data.items():
        r3 = {k: v["r3"] for k, v in cases.items() if np.isfinite(v["r3"]["reduction"])}
        r100 = [v["r100"] for v in cases.values() if np.isfinite(v["r100"]["reduction"])]
        noise = [v["noise"] for v in cases.values() if np.isfinite(v["noise"])]
        if not r3:
            continue
        best = max(r3, key=lambda k: r3[k]["reduction"])
        worst = min(r3, key=lambda k: r3[k]["reduction"])

        def pct(r: Any) -> str:
            return format_reduction(r, interval=False) + " %"

        text = (
            f"**{comp}**: at ±3 nm it cuts the PID's mean most on {best[1]} in {where(best[0])} "
            f"({pct(r3[best])}) and least on {worst[1]} in {where(worst[0])} "
            f"({pct(r3[worst])})"
        )
        if r100:
            lo = min(r100, key=lambda r: r["reduction"])
            hi = max(r100, key=lambda r: r["reduction"])
            text += f"; at ±100 nm {pct(lo)} … {pct(hi)}"
        unsettled = sum(int(v["r3"]["not_settled_other"]) for v in cases.values())
        steps = sum(int(v["r3"]["n"]) for v in cases.values())
        if unsettled:
            text += f"; {unsettled} of {steps} steps unsettled at ±3 nm"
        if noise:
            text += f"; in-position noise {min(noise):.2f} … {max(noise):.2f} × the PID's"
        offsets = [v["offset"] for v in cases.values() if v["offset"]]
        if offsets:
            text += (
                f"; its move ends {min(offsets) * 1e3:.1f} … {max(offsets) * 1e3:.1f} ms after "
                "the unshaped one, counted in its times"
            )
        for exp, (law, d) in drivers.get(comp, {}).items():
            text += f". Measured, experiment {exp[-1]}: " + _driver_text(law, d)
        lines.append(text + ".")
    return lines


def _figure(ctx: Context, res: ShootoutResult, key: str, label: str) -> Figure:
    fig = res.plot(title=f"Shoot-out, {label}")
    return save(fig, ctx, f"fig_shootout_{key}.png", f"Shoot-out, {label}: mean and 5–95 % band")
