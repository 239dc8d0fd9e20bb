"""Measured evidence behind the report's explanations.

Every reason the report gives for a number (why a reduction is small at one tolerance, why a
tail creeps) must come with a number the run measured. The campaigns keep only metrics, so the
evidence re-simulates a sample of their steps in full, each with its drawn friction, and reads
off what the explanation claims: the error at the end of the profile, and the friction regime
(pre-rolling or sliding, :func:`niasa.theory.tail_regime`) when the step settles into each band.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from niasa.campaigns import CampaignResult
from niasa.control import Niasa, Pid
from niasa.friction import Dahl
from niasa.profiles import PointToPoint, point_to_point
from niasa.reproduce.context import Context
from niasa.simulation import Start, simulate
from niasa.stage import Stage
from niasa.theory import tail_regime, tail_window
from niasa.trace import CHANNELS, Trace

__all__ = ["ExampleTrace", "StepEvidence", "pick_steps", "resimulate_steps", "step_evidence"]

WINDOW = 5e-3
"""Stretch before the settling instant whose friction regime is read [s]."""

SLIDING = 0.95
"""|F|/fc at which a step counts as sliding (Dahl friction approaches fc only while sliding)."""


@dataclass(frozen=True, eq=False)
class ExampleTrace(Trace):
    """A campaign step re-simulated in full (:func:`resimulate_steps`), with the friction drawn
    for it, so that a figure can say which step it shows."""

    drawn: Dahl | None = None


def pick_steps(
    ctx: Context, result: CampaignResult, name: str, count: int, salt: int
) -> list[tuple[float, float]]:
    """The drawn friction ``(sigma, fc)`` of ``count`` steps of controller ``name`` in
    ``result``, picked at random (seeded by the run's seed and ``salt``); the same steps for
    every controller of the campaign."""
    rng = np.random.default_rng(ctx.seed + salt)
    steps = result.steps[result.steps.controller == name]
    picks = rng.choice(len(steps), size=min(count, len(steps)), replace=False)
    return [(float(steps.sigma.iloc[k]), float(steps.fc.iloc[k])) for k in picks]


def resimulate_steps(
    ctx: Context,
    move: PointToPoint,
    rows: list[tuple[float, float]],
    controller: Pid | Niasa,
    record: float,
) -> list[ExampleTrace]:
    """Steps of ``move`` re-simulated in full, one per drawn friction ``(sigma, fc)`` in
    ``rows``, each after one step back (from which it inherits position, velocity, friction,
    model friction and integral, as in a campaign chain), with ``record`` [s] after the move.
    The profiles are the analytic ones, so the feedforward is exactly the campaign's."""
    d = move.distance
    back = point_to_point(-d, move.accel, move.vmax, move.jerk, start=move.start + d)
    traces = []
    for k, (sigma, fc) in enumerate(rows):
        stage = ctx.stage.replace(friction=Dahl(sigma, fc, ctx.stage.friction.shape))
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
    """Share of re-simulated steps whose friction reaches :data:`SLIDING` of its Coulomb level
    during the step (the contact leaves pre-rolling and slides)."""


def step_evidence(
    ctx: Context,
    move: PointToPoint,
    result: CampaignResult,
    name: str,
    controller: Pid | Niasa,
    count: int,
    record: float = 1.0,
) -> StepEvidence:
    """Evidence for controller ``name`` of ``result``: ``count`` of its steps re-simulated with
    their drawn friction (the same steps for every controller of the campaign)."""
    traces = [
        (ctx.stage.replace(friction=tr.drawn), tr)
        for tr in resimulate_steps(
            ctx, move, pick_steps(ctx, result, name, count, 17), controller, record
        )
    ]
    sign = float(np.sign(move.distance)) or 1.0
    ends = np.array([_at_end(tr) for _, tr in traces]) * sign
    settling = result.settling(name)
    inside = {
        float(t): float(np.mean(settling[:, j] == 0.0)) for j, t in enumerate(result.tolerances)
    }
    pre = {float(t): _prerolling_at_settling(traces, float(t)) for t in result.tolerances}
    tails = []
    for stage, tr in traces:
        k0, k1 = tail_window(tr, 100e-9, 3e-9)
        if k1 > k0:
            tails.append(tail_regime(tr, stage, k0, k1).prerolling)
    return StepEvidence(
        steps=len(traces),
        end_error=float(np.mean(ends)),
        end_error_abs=float(np.mean(np.abs(ends))),
        inside_at_end=inside,
        prerolling_at_settling=pre,
        tail_prerolling=float(np.mean(tails)) if tails else float("nan"),
        sliding=float(
            np.mean([np.max(np.abs(tr.friction)) >= SLIDING * st.friction.fc for st, tr in traces])
        ),
    )


def _at_end(tr: Trace) -> float:
    return float(tr.error[min(int(np.searchsorted(tr.t, tr.move_end)), tr.t.size - 1)])


def _prerolling_at_settling(traces: list[tuple[Stage, Trace]], tol: float) -> float:
    flags = []
    for stage, tr in traces:
        w = max(1, round(WINDOW * stage.sample_rate))
        ts = float(tr.settling_time(tol))
        if not np.isfinite(ts) or ts <= 0.0:
            continue
        k = int(np.searchsorted(tr.t, tr.move_end + ts))
        flags.append(tail_regime(tr, stage, max(0, k - w), k).prerolling)
    return float(np.mean(flags)) if flags else float("nan")
