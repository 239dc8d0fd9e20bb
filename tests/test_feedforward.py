"""Feedforward timing through the Python API: the interval rule (default) and the sampled form.

The exact-answer derivation and the full delay x substeps grid are in niasa-core's
``tests/feedforward.rs``; here the same pure-feedforward case checks that the binding, ``simulate``
and campaigns carry the rule.
"""

from __future__ import annotations

import niasa
import numpy as np
import pytest
from niasa.export import export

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
    returns to zero at rest. It is the error the snap feedforward ``ksff = −m T²/12`` removes
    (below)."""
    move = niasa.profiles.point_to_point(5e-3, 10.0, None, 1000.0, snap=snap)
    tr = niasa.simulate(STAGE, PURE_FF, move, move.duration + 0.01)
    e = tr.reference - tr.position
    period = 1.0 / STAGE.sample_rate
    assert np.max(np.abs(e)) == pytest.approx(period**2 * 10.0 / 12.0, rel=1e-8)
    assert abs(e[-1]) < 1e-15


SNAP_MOVE = niasa.profiles.point_to_point(5e-3, 10.0, None, 1000.0, snap=4e5)


def _snap_ff_worst(stage: niasa.Stage, ksff: float) -> float:
    pid = PURE_FF.replace(ksff=ksff)
    tr = niasa.simulate(stage, pid, SNAP_MOVE, SNAP_MOVE.duration + 0.01)
    return float(np.max(np.abs(tr.reference - tr.position)))


@pytest.mark.parametrize("delay", [0, 1, 2])
def test_snap_feedforward_at_minus_m_t2_over_12_cuts_the_13nm_lead_to_picometres(delay) -> None:
    """Fails if the snap term is missing (the 13.02 nm lead stays), has the wrong sign (twice
    it), reads the wrong interval's snap (one interval off leaves 0.16 or 2.3 nm, below) or the
    binding drops the jerk channel or its lookahead: friction-free rigid stage, no noise, no
    quantisation, pure feedforward ``kaff = m`` on a snap-limited 5 mm move (10 m/s², 1000
    m/s³, 4e5 m/s⁴), with ``ksff = −m T²/12`` [N·s⁴/m] the tracking error during the move is
    at the picometre level."""
    stage = STAGE.replace(delay_samples=delay, encoder_resolution=0.0)
    period = 1.0 / stage.sample_rate
    lead = period**2 * 10.0 / 12.0
    rule = -stage.mass * period**2 / 12.0
    assert _snap_ff_worst(stage, 0.0) == pytest.approx(lead, rel=1e-8)
    assert _snap_ff_worst(stage, rule) < 1e-12
    assert _snap_ff_worst(stage, -rule) == pytest.approx(2.0 * lead, rel=1e-3)


@pytest.mark.parametrize(("shift", "worst"), [(0, 6.017e-13), (-1, 1.628e-10), (1, None)])
def test_snap_feedforward_rule_against_an_independent_rigid_mass(shift: int, worst) -> None:
    """Fails if niasa's rule is not the interval-mean snap of the hold interval: an independent
    zero-order-hold rigid mass (closed-form step per interval, numpy) driven by
    ``m Δv/T − (m T²/12) (j[i+1+s] − j[i+s])/T`` over interval ``i`` gives 0.60 pm at ``s = 0``
    (niasa's trace, to 1e-16 m), 0.16 nm one interval late (``s = −1``) and, one early, a
    velocity offset ``(T²/12) j[1]`` that never returns (over 1 nm in this record)."""
    period = 1.0 / STAGE.sample_rate
    n = round((SNAP_MOVE.duration + 0.01) * STAGE.sample_rate)
    p, v, _, j = SNAP_MOVE.sample_jerk(np.arange(n + 3) * period)
    jk = lambda k: j[np.clip(k, 0, n + 2)]  # noqa: E731
    i = np.arange(n)
    force = STAGE.mass * (np.diff(v)[:n] / period) - STAGE.mass * period / 12.0 * (
        jk(i + 1 + shift) - jk(i + shift)
    )
    x, vel, err = 0.0, 0.0, 0.0
    for k in range(n):
        x += vel * period + force[k] * period**2 / (2.0 * STAGE.mass)
        vel += force[k] * period / STAGE.mass
        err = max(err, abs(p[k + 1] - x))
    if worst is None:
        assert err > 1e-9
    else:
        assert err == pytest.approx(worst, rel=1e-3)
    if shift == 0:
        assert (
            abs(
                _snap_ff_worst(STAGE.replace(encoder_resolution=0.0), -STAGE.mass * period**2 / 12)
                - err
            )
            < 1e-16
        )


def test_snap_feedforward_is_zero_by_default_and_refused_where_it_cannot_act() -> None:
    """Fails if ``ksff`` is not 0 by default, or a non-zero one is silently ignored: with the
    sampled rule, on a reference without jerk (a position array, the identification profile),
    or on export to niasa-control, which has no snap term."""
    assert niasa.Pid(1.0, 0.0, 0.0).ksff == 0.0
    with pytest.raises(niasa.ParameterError, match="ksff"):
        niasa.Pid(0.0, 0.0, 0.0, kaff=1.0, ksff=-1e-9, feedforward_timing="sampled")
    pid = PURE_FF.replace(ksff=-1e-9)
    for reference in (np.zeros(100), niasa.profiles.decaying_sine()):
        with pytest.raises(niasa.ParameterError, match="ksff"):
            niasa.simulate(STAGE, pid, reference, 0.01)
    with pytest.raises(niasa.ParameterError, match="ksff"):
        export(pid, niasa.Stage.als130h())
