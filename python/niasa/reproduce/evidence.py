"""Measured evidence behind the report's explanations.

Every reason the report gives for a number (why a reduction is small at one tolerance, why a
tail creeps) must come with a number the run measured. The campaigns keep only metrics, so the
evidence re-simulates a sample of their steps in full, each with its drawn friction, and reads
off what the explanation claims: the error at the end of the profile, and the friction regime
(pre-rolling or sliding, :func:`niasa.theory.tail_regime`) when the step settles into each band.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from niasa.campaigns import CampaignResult
from niasa.control import Controller
from niasa.friction import Dahl, FrictionModel
from niasa.profiles import PointToPoint, point_to_point
from niasa.reproduce.context import Context
from niasa.simulation import Start, simulate
from niasa.stage import Stage
from niasa.theory import tail_regime, tail_window
from niasa.trace import CHANNELS, Trace

__all__ = [
    "ExampleTrace",
    "StepEvidence",
    "pick_steps",
    "resimulate_steps",
    "step_evidence",
    "tail_stiffness",
]

WINDOW = 5e-3
"""Stretch before the settling instant whose friction regime is read [s]."""

SLIDING = 0.95
"""|F|/fc at which a step counts as sliding (Dahl friction approaches fc only while sliding)."""


@dataclass(frozen=True, eq=False)
class ExampleTrace(Trace):
    """A campaign step re-simulated in full (:func:`resimulate_steps`), with the friction drawn
    for it, so that a figure can say which step it shows."""

    drawn: FrictionModel | None = None


def pick_steps(
    ctx: Context, stage: Stage, result: CampaignResult, name: str, count: int, salt: int
) -> list[FrictionModel]:
    """The friction drawn for ``count`` steps of controller ``name`` in ``result`` (a campaign
    on ``stage``), picked at random (seeded by the run's seed and ``salt``); the same steps for
    every controller of the campaign. A Dahl stage's table holds the drawn ``sigma``, ``fc``;
    another model's holds the scales it applied."""
    rng = np.random.default_rng(ctx.seed + salt)
    steps = result.steps[result.steps.controller == name]
    picks = rng.choice(len(steps), size=min(count, len(steps)), replace=False)
    nominal = stage.friction
    if nominal is None:
        raise ValueError("the stage has no friction to draw from")
    if isinstance(nominal, Dahl):
        return [
            Dahl(float(steps.sigma.iloc[k]), float(steps.fc.iloc[k]), nominal.shape) for k in picks
        ]
    return [
        nominal.scaled(float(steps.stiffness_scale.iloc[k]), float(steps.force_scale.iloc[k]))
        for k in picks
    ]


def resimulate_steps(
    ctx: Context,
    stage: Stage,
    move: PointToPoint,
    models: list[FrictionModel],
    controller: Controller,
    record: float,
) -> list[ExampleTrace]:
    """Steps of ``move`` on ``stage`` re-simulated in full, one per drawn friction model in
    ``models``, each after one step back (from which it inherits position, velocity, friction,
    model friction and integral, as in a campaign chain), with ``record`` [s] after the move.
    The profiles are the analytic ones, so the feedforward is exactly the campaign's."""
    d = move.distance
    back = point_to_point(-d, move.accel, move.vmax, move.jerk, start=move.start + d)
    traces = []
    plant = stage
    for k, model in enumerate(models):
        stage = plant.replace(friction=model)
        seed = ctx.seed + 1000 + k
        prior = simulate(stage, controller, back, back.duration + 0.3, seed=seed)
        start = Start(
            position=float(prior.position[-1]),
            velocity=float(prior.velocity[-1]),
            friction=float(prior.friction[-1]),
            friction_model=float(prior.friction_model[-1]),
            integrator=float(prior.integrator[-1]),
        )
        tr = simulate(stage, controller, move, move.duration + record, seed=seed + 1, start=start)
        traces.append(
            ExampleTrace(
                **{c: getattr(tr, c) for c in CHANNELS},
                move_end=tr.move_end,
                drawn=stage.friction,
            )
        )
    return traces


@dataclass(frozen=True)
class StepEvidence:
    """What re-simulated steps of one controller show (SI units; shares in [0, 1])."""

    steps: int
    """Re-simulated steps."""
    end_error: float
    """Mean signed error ``r − x`` at the end of the profile [m] (sign towards the move)."""
    end_error_abs: float
    """Mean ``|r − x|`` at the end of the profile [m]."""
    inside_at_end: dict[float, float]
    """Per tolerance [m]: share of the campaign's steps already inside the band when the profile
    ends and never leaving it (settling time 0)."""
    prerolling_at_settling: dict[float, float]
    """Per tolerance [m]: share of re-simulated steps whose friction is in pre-rolling (velocity
    reversals or σ′ ≥ 0.2 σ over the last 5 ms) when they settle into the band, among those that
    settle after the profile ends."""
    tail_prerolling: float
    """Share of final approaches (last exit of ±100 nm to ±3 nm) in pre-rolling."""
    sliding: float
    """Share of re-simulated steps whose friction reaches :data:`SLIDING` of its force bound
    during the step (the contact leaves pre-rolling and slides)."""
    tail_stiffness: float
    """Median effective friction stiffness dF/dx over the end of the final approaches, from the
    last exit of ±10 nm to ±3 nm, where the ±3 nm settling time is decided [N/m]
    (:func:`tail_stiffness`)."""


def step_evidence(
    ctx: Context,
    plant: Stage,
    move: PointToPoint,
    result: CampaignResult,
    name: str,
    controller: Controller,
    count: int,
    record: float = 1.0,
) -> StepEvidence:
    """Evidence for controller ``name`` of ``result`` (a campaign on ``plant``): ``count`` of
    its steps re-simulated with their drawn friction (the same steps for every controller of
    the campaign). The friction regime (pre-rolling or sliding) is read with Dahl's slope law,
    so on a plant of another model those shares are NaN; the tail stiffness is model-free."""
    models = pick_steps(ctx, plant, result, name, count, 17)
    traces = [
        (plant.replace(friction=tr.drawn), tr)
        for tr in resimulate_steps(ctx, plant, move, models, controller, record)
    ]
    dahl = isinstance(plant.friction, Dahl)
    sign = float(np.sign(move.distance)) or 1.0
    ends = np.array([_at_end(tr) for _, tr in traces]) * sign
    settling = result.settling(name)
    inside = {
        float(t): float(np.mean(settling[:, j] == 0.0)) for j, t in enumerate(result.tolerances)
    }
    nan = float("nan")
    pre = {
        float(t): _prerolling_at_settling(traces, float(t)) if dahl else nan
        for t in result.tolerances
    }
    tails, stiffness = [], []
    for stage, tr in traces:
        k0, k1 = tail_window(tr, 100e-9, 3e-9)
        if dahl and k1 > k0 + 10:
            tails.append(tail_regime(tr, stage, k0, k1).prerolling)
        k0, k1 = tail_window(tr, 10e-9, 3e-9)
        if k1 > k0 + 10:
            stiffness.append(tail_stiffness(tr, k0, k1))
    return StepEvidence(
        steps=len(traces),
        end_error=float(np.mean(ends)),
        end_error_abs=float(np.mean(np.abs(ends))),
        inside_at_end=inside,
        prerolling_at_settling=pre,
        tail_prerolling=float(np.mean(tails)) if tails else nan,
        sliding=float(
            np.mean([np.max(np.abs(tr.friction)) >= SLIDING * _bound(st) for st, tr in traces])
        ),
        tail_stiffness=float(np.median(stiffness)) if stiffness else nan,
    )


def tail_stiffness(tr: Trace, k0: int, k1: int) -> float:
    """The friction's effective local stiffness dF/dx [N/m] over samples ``k0 … k1 - 1``: the
    least-squares slope of the recorded friction force against the true position (model-free,
    so it reads any friction model the same way)."""
    x = tr.position[k0:k1] - np.mean(tr.position[k0:k1])
    f = tr.friction[k0:k1] - np.mean(tr.friction[k0:k1])
    denom = float(np.dot(x, x))
    return float(np.dot(x, f) / denom) if denom > 0 else float("nan")


def _at_end(tr: Trace) -> float:
    return float(tr.error[min(int(np.searchsorted(tr.t, tr.move_end)), tr.t.size - 1)])


def _bound(stage: Stage) -> float:
    """The largest force [N] the stage's friction holds at rest."""
    if stage.friction is None:
        raise ValueError("the stage has no friction")
    return stage.friction.force_bound


def _prerolling_at_settling(traces: Sequence[tuple[Stage, Trace]], tol: float) -> float:
    flags = []
    for stage, tr in traces:
        w = max(1, round(WINDOW * stage.sample_rate))
        ts = float(tr.settling_time(tol))
        if not np.isfinite(ts) or ts <= 0.0:
            continue
        k = int(np.searchsorted(tr.t, tr.move_end + ts))
        flags.append(tail_regime(tr, stage, max(0, k - w), k).prerolling)
    return float(np.mean(flags)) if flags else float("nan")
