"""Feedforward timing through the Python API: the interval rule (default) and the sampled form.

The exact-answer derivation and the full delay x substeps grid are in niasa-core's
``tests/feedforward.rs``; here the same pure-feedforward case checks that the binding, ``simulate``
and campaigns carry the rule.
"""

from __future__ import annotations

import niasa
import numpy as np
import pytest

STAGE = niasa.Stage.als130h(noise=False, friction=None).replace(current_bandwidth=None)
PURE_FF = niasa.Pid(0.0, 0.0, 0.0, kaff=STAGE.mass)


def _worst_error(pid: niasa.Pid, stage: niasa.Stage, distance: float) -> float:
    move = niasa.profiles.point_to_point(distance, 10.0)
    tr = niasa.simulate(stage, pid, move, move.duration + 0.01)
    return float(np.max(np.abs(tr.reference - tr.position)))


@pytest.mark.parametrize("delay", [0, 1, 2])
def test_pure_interval_feedforward_follows_a_4mm_move_exactly(delay: int) -> None:
    stage = STAGE.replace(delay_samples=delay)
    assert _worst_error(PURE_FF, stage, 4e-3) <= 1e-12


def test_interval_is_the_default_and_sampled_is_reachable() -> None:
    assert PURE_FF.feedforward_timing == "interval"
    late = PURE_FF.replace(feedforward_timing="sampled")
    assert _worst_error(late, STAGE, 4e-3) > 50e-9  # the first interval's m·a·T²/2 and more


def test_sampled_feedforward_is_niasa_0_1_arithmetic() -> None:
    """The sampled form is the old rule: kaff·a_ref(kT) through the delay, nothing primed."""
    pid = niasa.Pid(0.0, 0.0, 0.0, kaff=STAGE.mass, feedforward_timing="sampled")
    move = niasa.profiles.point_to_point(4e-3, 10.0)
    tr = niasa.simulate(STAGE, pid, move, 0.05)
    _, _, a = move.sample(tr.t)
    assert np.array_equal(tr.control, STAGE.mass * a)
    # a_ref(0) = 0 and the command of sample 1 acts over the third interval: two intervals of
    # the move pass without feedforward (what the interval rule fixes).
    assert np.all(tr.current[:2] == 0.0) and tr.current[2] > 0.0


def test_interval_feedforward_primes_the_delay_line() -> None:
    move = niasa.profiles.point_to_point(4e-3, 10.0)
    tr = niasa.simulate(STAGE, PURE_FF, move, 0.05)
    force = tr.current * STAGE.force_constant
    # Every interval, the first one included, gets the mass times the mean acceleration.
    _, v, _ = move.sample(np.arange(tr.t.size + 1) * STAGE.period)
    assert np.allclose(force, STAGE.mass * np.diff(v) / STAGE.period, rtol=1e-12, atol=1e-12)


def test_unknown_timing_is_refused_with_its_name() -> None:
    with pytest.raises(niasa.ParameterError, match="feedforward_timing"):
        niasa.Pid(1.0, 0.0, 0.0, feedforward_timing="early")  # type: ignore[arg-type]


def test_campaigns_use_the_timing_rule() -> None:
    stage = niasa.Stage.als130h()
    high = niasa.tunings.high_performance(stage)
    move = niasa.profiles.point_to_point(5e-3, 10.0)
    kw = {"record": 0.2, "in_position_window": 0.05, "seed": 1, "progress": False}
    pattern = niasa.StepPattern(up=1, back=1, passes=1)
    res = niasa.campaign(
        stage,
        {"interval": high, "sampled": high.replace(feedforward_timing="sampled")},
        move,
        pattern,
        **kw,
    )
    peak = res.steps.groupby("controller")["peak_error"].max()
    assert peak["interval"] < peak["sampled"]


@pytest.mark.parametrize("snap", [None, 4e5])
def test_interval_feedforward_leads_a_jerk_limited_move_by_exactly_t2_a_over_12(snap) -> None:
    """Fails if the interval rule's timing changes: its zero-order hold of the interval-mean
    acceleration moves the mass along the reference's velocity samples exactly, so on a move
    whose acceleration ramps (jerk- or snap-limited) the position leads by the trapezoid rule's
    error, ``−(T²/12)(a(t) − a(0))`` — ``T² a_max/12`` = 13.02 nm at 10 m/s² and 8 kHz — and
    returns to zero at rest. It is the error a snap feedforward of gain ``−m T²/12`` on the
    interval-mean snap removes (niasa has no snap feedforward yet)."""
    move = niasa.profiles.point_to_point(5e-3, 10.0, None, 1000.0, snap=snap)
    tr = niasa.simulate(STAGE, PURE_FF, move, move.duration + 0.01)
    e = tr.reference - tr.position
    period = 1.0 / STAGE.sample_rate
    assert np.max(np.abs(e)) == pytest.approx(period**2 * 10.0 / 12.0, rel=1e-8)
    assert abs(e[-1]) < 1e-15
