"""Issue 23 through the Python API: the mended default rules, NPID and the shoot-out's default
set. The laws' arithmetic is tested on exact cases in niasa-core
(``crates/niasa-core/tests/rivals.rs``); here the binding, the rules and the set."""

from __future__ import annotations

import niasa
import numpy as np
import pytest

STAGE = niasa.Stage.als130h()
QUIET = niasa.Stage.als130h(noise=False)
PID = niasa.tunings.factory(STAGE)
DAHL = STAGE.friction
MOVE = niasa.profiles.point_to_point(1e-3, 1.0)
FREQS = np.geomspace(1.0, 0.49 * STAGE.sample_rate, 600)


def test_observer_integral_names_are_factors_on_ki() -> None:
    """Fails if "drop"/"keep" are not stored as 0/1, or a bad value is not named."""
    assert niasa.DisturbanceObserver(PID, 1.8, 50.0).integral == 0.0
    assert niasa.DisturbanceObserver(PID, 1.8, 50.0, "keep").integral == 1.0
    assert niasa.DisturbanceObserver(PID, 1.8, 50.0, 0.25).integral == 0.25
    with pytest.raises(niasa.ParameterError, match="integral"):
        niasa.DisturbanceObserver(PID, 1.8, 50.0, "half")  # type: ignore[arg-type]
    with pytest.raises(niasa.ParameterError, match="integral"):
        niasa.DisturbanceObserver(PID, 1.8, 50.0, -1.0)
    for bad in (0, 5, 2.0, True):
        with pytest.raises(niasa.ParameterError, match="q_order"):
            niasa.DisturbanceObserver(PID, 1.8, 50.0, q_order=bad)  # type: ignore[arg-type]
    with pytest.raises(niasa.ParameterError, match="proper"):
        niasa.DisturbanceObserver(PID, 1.8, 50.0, proper=1)  # type: ignore[arg-type]


def test_observer_integral_factor_reaches_the_core() -> None:
    """Fails if the binding drops ``integral``: the integral grows at ``factor · kI T e``."""
    for factor in (0.0, 0.5, 1.0):
        dob = niasa.DisturbanceObserver(PID, STAGE.mass, 50.0, factor)
        tr = niasa.simulate(QUIET, dob, MOVE, 0.1)
        step = np.diff(tr.integrator)
        want = factor * PID.ki * QUIET.period * tr.error[1:]
        assert np.allclose(step, want, rtol=0, atol=1e-12), factor


def test_observer_forms_reach_the_core() -> None:
    """Fails if ``q_order`` or ``proper`` is lost on the way to niasa-core (each changes the
    estimate)."""
    base = niasa.DisturbanceObserver(PID, STAGE.mass, 50.0)
    runs = [
        niasa.simulate(QUIET, base.replace(**v), MOVE, 0.05).friction_model
        for v in ({}, {"q_order": 3}, {"proper": False})
    ]
    assert not np.array_equal(runs[0], runs[1]) and not np.array_equal(runs[0], runs[2])


def _resets(tr: niasa.Trace, fraction: float) -> np.ndarray:
    """Samples at which the integral was reset: ``I[k] = (1 − fraction) I[k−1]``."""
    prev, now = tr.integrator[:-1], tr.integrator[1:]
    hit = (now == prev - fraction * prev) & (tr.error[1:] * tr.error[:-1] < 0)
    return np.flatnonzero(hit) + 1


def test_reset_once_per_move_fires_once_after_the_move_and_every_fires_repeatedly() -> None:
    """Fails if once-per-move resets more than once per move or during the move, or "every"
    stopped resetting at each crossing (niasa 0.2's law)."""
    band = 60e-9
    move = niasa.profiles.point_to_point(5e-3, 1.0)
    every_tr = niasa.simulate(STAGE, niasa.ResetPid(PID, band, "every"), move, 1.0, seed=3)
    every = _resets(every_tr, 1.0)
    once_tr = niasa.simulate(STAGE, niasa.ResetPid(PID, band, fraction=0.5), move, 1.0, seed=3)
    once = _resets(once_tr, 0.5)
    assert len(every) > 1
    assert len(once) == 1 and once_tr.t[once[0]] >= move.duration


def test_reset_mode_is_checked() -> None:
    with pytest.raises(niasa.ParameterError, match="mode"):
        niasa.ResetPid(PID, 1e-8, "sometimes")  # type: ignore[arg-type]
    with pytest.raises(niasa.ParameterError, match="fraction"):
        niasa.ResetPid(PID, 1e-8, fraction=1.5)
    with pytest.raises(niasa.ParameterError, match="dwell"):
        niasa.ResetPid(PID, 1e-8, "dwell", dwell=-1.0)


def test_dither_default_moves_the_free_mass_its_stated_fraction_of_the_prerolling_length() -> None:
    """Fails if the amplitude rule is not ``fraction (fc/σ) m ω²``: checked against the free
    mass's response, x = A / (m ω²), of a noise-free friction-free stage driven open loop."""
    d = niasa.Dither.default(PID, DAHL, STAGE.mass, 1000.0, 0.25)
    w = 2 * np.pi * 1000.0
    assert d.amplitude / (STAGE.mass * w**2) == pytest.approx(0.25 * DAHL.fc / DAHL.sigma)
    assert d.fade > 0


def test_dither_fade_leaves_no_step_at_switch_off() -> None:
    """Fails if the dither still switches off with a step: the dither force (control minus the
    same run without it, before the runs diverge) falls to zero through small values."""
    quiet = QUIET.replace(friction=None)
    d = niasa.Dither(PID, 0.2, 1000.0, off_band=50e-9, off_hold=0.005, fade=0.01)
    tr = niasa.simulate(quiet, d, MOVE, 0.3)
    n = round(0.01 / quiet.period)
    # The dither force is in the control; its last samples are the fade's tail.
    base = niasa.simulate(quiet, PID, MOVE, 0.3)
    diff = tr.control - base.control
    last = np.flatnonzero(np.abs(diff) > 1e-6)[-1]
    # Over the fade the envelope is linear: |dither| ≤ A (1 - j/n) on its j-th sample.
    j = np.arange(n)
    assert np.all(np.abs(diff[last + 1 - n : last + 1]) <= 0.2 * (1 - j / n) + 0.05)
    assert abs(diff[last]) < 0.05


def test_feedforward_default_gets_niasas_model() -> None:
    """Fails if friction feedforward gets more (or other) model information than NIASA."""
    n = niasa.Niasa.for_stage(PID, STAGE)
    ff = niasa.FrictionFeedforward.default(PID, DAHL)
    assert ff.model == niasa.Dahl(n.sigma_hat, n.fc_hat, n.shape)
    half = niasa.FrictionFeedforward.default(PID, DAHL, "reference", 0.5, fc_fraction=1.0)
    assert half.model == niasa.Dahl(0.5 * DAHL.sigma, DAHL.fc) and half.drive == "reference"


def test_variable_gain_default_is_the_largest_gain_with_30_degrees_on_the_sliding_loop() -> None:
    """Fails if the rule's gain leaves less than 30° of margin, or a 2 % larger gain would
    still keep it (it is not the largest), on both of the paper's tunings."""
    for pid in (PID, niasa.tunings.high_performance(STAGE)):
        v = niasa.VariableGainIntegral.default(pid, DAHL, STAGE)
        top = 1.0 + 4e6 / pid.kp
        pm = niasa.linear_loop(STAGE, pid.replace(ki=v.gain * pid.ki), FREQS).phase_margin_deg
        assert pm >= 30.0 - 1e-6
        if v.gain < top:
            more = pid.replace(ki=1.02 * v.gain * pid.ki)
            assert niasa.linear_loop(STAGE, more, FREQS).phase_margin_deg < 30.0
        assert v.band == pytest.approx(DAHL.fc / DAHL.sigma)


def test_npid_schedule_reaches_the_core() -> None:
    """Fails if the binding loses ``band`` or ``gain``: the integral grows at the documented
    schedule ``kI (1 + (gain − 1) max(0, 1 − |e|/band)) e T``."""
    band, gain = 80e-9, 6.0
    tr = niasa.simulate(QUIET, niasa.Npid(PID, band, gain), MOVE, 0.2)
    e = tr.error[1:]
    g = 1 + (gain - 1) * np.clip(1 - np.abs(e) / band, 0, None)
    free = np.abs(tr.integrator[1:]) < QUIET.current_limit * QUIET.force_constant
    step = np.diff(tr.integrator)
    want = PID.ki * QUIET.period * g * e
    assert np.allclose(step[free], want[free], rtol=0, atol=1e-12)
    assert np.any((np.abs(e) < band) & free)


def test_the_default_set_is_declared_once_and_used_by_the_report(monkeypatch) -> None:
    """Fails if the report's section 13 (or ``niasa shootout``, through the same
    ``niasa.campaigns.shootout.rivals``) builds its own set instead of
    ``niasa.compensators.defaults`` plus the shaped baseline right after the PID, or the set
    lacks a law or holds a non-controller."""
    from types import SimpleNamespace

    from niasa.reproduce import exp_shootout

    got = niasa.compensators.defaults(STAGE, PID, niasa=niasa.tunings.niasa_for(PID))
    assert list(got) == [
        "PID",
        "PID+NIASA",
        "friction FF",
        "DOB",
        "reset",
        "variable gain",
        "dither",
        "NPID",
        "HIGS",
        "friction observer",
        "impulsive",
    ]
    assert all(isinstance(c, niasa.control.CONTROLLERS) for c in got.values())
    calls = []
    monkeypatch.setattr(niasa.compensators, "defaults", lambda *a, **k: calls.append((a, k)) or got)
    ctx = SimpleNamespace(stage=STAGE, niasa=niasa.tunings.niasa_for)
    move = niasa.profiles.point_to_point(1e-3, 2.0)
    rows, moves = exp_shootout.laws(ctx, PID, move)  # type: ignore[arg-type]
    assert list(rows) == ["PID", exp_shootout.SHAPED, *list(got)[1:]]
    assert all(rows[k] is got[k] for k in got) and list(moves) == [exp_shootout.SHAPED]
    assert calls and calls[0][0] == (STAGE, PID)


def test_higs_sector_holds_in_closed_loop() -> None:
    """Fails if the binding loses a parameter or the sector is left: inside the band
    ``0 ≤ e I ≤ k_h e²`` at every sample (the sector condition)."""
    h = niasa.Higs.default(PID, DAHL)
    tr = niasa.simulate(STAGE, h, niasa.profiles.point_to_point(5e-3, 1.0), 0.6, seed=2)
    inside = np.abs(tr.error) < h.band
    e, i = tr.error[inside], tr.integrator[inside]
    assert inside.sum() > 100
    assert np.all(e * i >= 0) and np.all(e * i <= h.k_h * e**2 * (1 + 1e-12))


def test_higs_with_zero_band_is_the_base_pid_bit_for_bit() -> None:
    """Fails if the HIGS changes the PID where its sector never applies."""
    k_h = 524288.0  # a power of two: omega_h · k_h == ki exactly
    h = niasa.Higs(PID, PID.ki / k_h, k_h, 0.0)
    a = niasa.simulate(STAGE, h, MOVE, 0.2, seed=5)
    b = niasa.simulate(STAGE, PID, MOVE, 0.2, seed=5)
    assert np.array_equal(a.control, b.control)


def test_friction_observer_default_gets_niasas_model_and_rate() -> None:
    """Fails if the observer gets other model information than NIASA, or another rate."""
    n = niasa.Niasa.for_stage(PID, STAGE)
    obs = niasa.FrictionObserver.default(PID, DAHL)
    want = niasa.MaxwellSlip.matching(niasa.Dahl(n.sigma_hat, n.fc_hat, n.shape), 8)
    assert obs.model == want and obs.gain == pytest.approx(1 / n.tau_d)


def test_friction_observer_without_correction_is_measured_feedforward_bit_for_bit() -> None:
    """Fails if the binding loses the model or the gain: gain 0 is friction feedforward of
    the same model on the measured drive, a non-zero gain is not."""
    slip = niasa.MaxwellSlip.matching(DAHL, 8)
    ff = niasa.simulate(STAGE, niasa.FrictionFeedforward(PID, slip), MOVE, 0.2, seed=6)
    zero = niasa.simulate(STAGE, niasa.FrictionObserver(PID, slip, 0.0), MOVE, 0.2, seed=6)
    some = niasa.simulate(STAGE, niasa.FrictionObserver(PID, slip, 100.0), MOVE, 0.2, seed=6)
    assert np.array_equal(ff.control, zero.control)
    assert not np.array_equal(ff.control, some.control)
    with pytest.raises(niasa.ParameterError, match="model"):
        niasa.FrictionObserver(PID, DAHL, 1.0)  # type: ignore[arg-type]


def test_impulsive_default_is_sized_to_niasas_prerolling_contact() -> None:
    """Fails if the rule uses other model information than NIASA's, or another sizing: half the
    contact period ``π √(m/σ̂)``, height ``σ̂/2`` per metre, band fc/σ, rest four widths."""
    n = niasa.Niasa.for_stage(PID, STAGE)
    law = niasa.ImpulsiveControl.default(PID, DAHL, STAGE.mass)
    assert law.pulse_width == pytest.approx(np.pi * np.sqrt(STAGE.mass / n.sigma_hat))
    assert law.stiffness == pytest.approx(n.sigma_hat / 2)
    assert law.band == pytest.approx(DAHL.fc / DAHL.sigma)
    assert law.rest == pytest.approx(4 * law.pulse_width)
    # A step H on the mass held by the contact spring σ̂ stops at 2H/σ̂ = e after that width.
    w = np.sqrt(n.sigma_hat / STAGE.mass)
    e = 5e-9
    h = law.stiffness * e
    assert (h / n.sigma_hat) * (1 - np.cos(w * law.pulse_width)) == pytest.approx(e)


def test_impulsive_first_pulse_reaches_the_core_where_documented() -> None:
    """Fails if the binding loses a parameter, a pulse fires during the move, or its height is
    not ``stiffness · e`` at its firing sample: the controls equal the PID's until the first
    pulse, which fires after the move's end inside the band."""
    law = niasa.ImpulsiveControl(PID, 50e-9, 1e-3, 1e6, rest=2e-3)
    a = niasa.simulate(QUIET, law, MOVE, 0.2)
    b = niasa.simulate(QUIET, PID, MOVE, 0.2)
    k = int(np.argmax(a.control != b.control))
    assert k > 0 and np.array_equal(a.control[:k], b.control[:k])
    end = int(np.ceil(2 * np.sqrt(1e-3) * QUIET.sample_rate))  # the move's end sample
    assert k >= end and abs(a.error[k]) < law.band
    assert a.control[k] - b.control[k] == pytest.approx(law.stiffness * a.error[k], rel=1e-9)


def test_impulsive_degenerate_is_the_base_pid_and_bad_input_is_named() -> None:
    """Fails if a zero band or zero height changes the PID, or a bad parameter is not named with
    its unit (a pulse shorter than a control sample included)."""
    b = niasa.simulate(STAGE, PID, MOVE, 0.2, seed=4)
    for band, k in ((0.0, 1e6), (1e-6, 0.0)):
        a = niasa.simulate(STAGE, niasa.ImpulsiveControl(PID, band, 1e-3, k), MOVE, 0.2, seed=4)
        assert np.array_equal(a.control, b.control)
    with pytest.raises(niasa.ParameterError, match=r"band.* m"):
        niasa.ImpulsiveControl(PID, -1e-9, 1e-3, 1e6)
    with pytest.raises(niasa.ParameterError, match=r"stiffness.*N/m"):
        niasa.ImpulsiveControl(PID, 1e-8, 1e-3, float("nan"))
    short = niasa.ImpulsiveControl(PID, 1e-8, 1e-5, 1e6)
    with pytest.raises(niasa.ParameterError, match=r"pulse_width.* s"):
        niasa.simulate(STAGE, short, MOVE, 0.1)
