"""simulate(): contracts of the loop — bit equality, quantisation, determinism, errors."""

from __future__ import annotations

import niasa
import numpy as np
import pytest
from niasa.trace import CHANNELS

STAGE = niasa.Stage.als130h()
MOVE = niasa.profiles.point_to_point(5e-3, 1.0)


def _equal(a: niasa.Trace, b: niasa.Trace) -> bool:
    return all(np.array_equal(getattr(a, c), getattr(b, c)) for c in CHANNELS)


def test_niasa_with_zero_sigma_hat_is_base_pid_bit_for_bit() -> None:
    pid = niasa.tunings.factory(STAGE)
    a = niasa.simulate(STAGE, pid, MOVE, 0.4, seed=7)
    b = niasa.simulate(STAGE, niasa.Niasa(pid, 0.01, 0.0, 0.6), MOVE, 0.4, seed=7)
    assert _equal(a, b)


def test_measured_position_is_whole_counts() -> None:
    tr = niasa.simulate(STAGE, niasa.tunings.factory(STAGE), MOVE, 0.3, seed=1)
    counts = tr.measured / STAGE.encoder_resolution
    assert np.max(np.abs(counts - np.round(counts))) < 1e-6
    assert np.max(np.abs(tr.measured - tr.position)) < 10e-9  # noise is nanometres, not more


def test_same_seed_same_result_other_seed_other_noise() -> None:
    ctrl = niasa.tunings.niasa_for(niasa.tunings.factory(STAGE))
    a = niasa.simulate(STAGE, ctrl, MOVE, 0.3, seed=11)
    b = niasa.simulate(STAGE, ctrl, MOVE, 0.3, seed=11)
    c = niasa.simulate(STAGE, ctrl, MOVE, 0.3, seed=12)
    assert _equal(a, b)
    assert not np.array_equal(a.measured, c.measured)


def test_noise_false_is_deterministic_and_quiet() -> None:
    pid = niasa.tunings.factory(STAGE)
    a = niasa.simulate(STAGE, pid, MOVE, 0.3, seed=1, noise=False)
    b = niasa.simulate(STAGE, pid, MOVE, 0.3, seed=2, noise=False)
    assert _equal(a, b)
    assert niasa.Stage.als130h(noise=False).sensor_noise == 0.0


def test_trace_shapes_units_and_move_end() -> None:
    tr = niasa.simulate(STAGE, niasa.tunings.factory(STAGE), MOVE, 0.25)
    assert len(tr) == 2000
    assert tr.move_end == pytest.approx(2 * np.sqrt(5e-3))
    assert tr.t[1] == pytest.approx(1 / 8000)
    np.testing.assert_array_equal(tr.error, tr.reference - tr.measured)
    assert np.max(np.abs(tr.friction)) <= STAGE.friction.fc
    # The amplifier output is the delayed command, saturated.
    assert np.max(np.abs(tr.current)) <= STAGE.current_limit
    np.testing.assert_allclose(tr.current[1:], tr.control[:-1] / STAGE.force_constant)


def test_current_saturates_at_the_limit() -> None:
    stage = STAGE.replace(current_limit=1.0)
    tr = niasa.simulate(
        stage, niasa.tunings.factory(STAGE), niasa.profiles.point_to_point(5e-3, 10.0), 0.2
    )
    assert np.max(np.abs(tr.current)) == pytest.approx(1.0)


def test_array_reference_equals_profile_reference() -> None:
    pid = niasa.tunings.factory(STAGE)
    a = niasa.simulate(STAGE, pid, MOVE, 0.3, seed=3)
    b = niasa.simulate(STAGE, pid, MOVE.sample(a.t)[0], 0.3, seed=3)
    assert np.array_equal(a.reference, b.reference)
    assert b.move_end == pytest.approx(a.move_end, abs=2 / 8000)


def test_divergence_is_an_error_with_a_time() -> None:
    unstable = niasa.Pid(kp=1e10, ki=0.0, kd=0.0)
    stage = STAGE.replace(current_limit=1e12)
    with pytest.raises(niasa.DivergenceError, match=r"diverged at t = ") as info:
        niasa.simulate(stage, unstable, MOVE, 1.0)
    assert isinstance(info.value, ArithmeticError)
    assert 0 < info.value.time < 1.0


@pytest.mark.parametrize(
    ("factory", "match"),
    [
        (lambda: niasa.Stage.als130h(mass=-1.0), r"mass.*kg"),
        (lambda: niasa.Stage.als130h(sample_rate=0.0), r"sample_rate.*Hz"),
        (lambda: niasa.Stage.als130h(force_constant=float("nan")), r"force_constant.*N/A"),
        (lambda: niasa.Stage.als130h(substeps=0), r"substeps"),
        (lambda: niasa.Stage.als130h(substeps=2.5), r"substeps"),
        (lambda: niasa.Stage.als130h(sensor_noise=-1e-9), r"sensor_noise.*m"),
        (lambda: niasa.Pid(-1.0, 0.0, 0.0), r"kp.*N/m"),
        (lambda: niasa.Pid(1.0, 0.0, 0.0, derivative_cutoff=0.0), r"derivative_cutoff.*Hz"),
        (lambda: niasa.Niasa(niasa.Pid(1, 1, 1), 0.0, 4e6, 0.6), r"tau_d.*s"),
        (lambda: niasa.Niasa(niasa.Pid(1, 1, 1), 0.01, -4e6, 0.6), r"sigma_hat.*N/m"),
        (lambda: niasa.Niasa(niasa.Pid(1, 1, 1), 0.01, 4e6, 0.0), r"fc_hat.*N"),
        (lambda: niasa.profiles.point_to_point(5e-3, 0.0), r"accel.*m/s\^2"),
        (lambda: niasa.profiles.point_to_point(5e-3, 1.0, vmax=-1), r"vmax.*m/s"),
        (lambda: niasa.simulate(STAGE, niasa.Pid(1, 1, 1), MOVE, -1.0), r"duration.*s"),
        (lambda: niasa.simulate(STAGE, "pid", MOVE, 1.0), r"controller"),
        (lambda: niasa.simulate(STAGE, niasa.Pid(1, 1, 1), [0.0, np.inf], 1.0), r"reference\[1\]"),
        (
            lambda: niasa.simulate(
                STAGE, niasa.Pid(1, 1, 1), MOVE, 0.1, start=niasa.Start(friction=5.0)
            ),
            r"start.friction.*N",
        ),
    ],
)
def test_bad_input_names_the_parameter(factory, match: str) -> None:
    with pytest.raises(niasa.ParameterError, match=match) as info:
        factory()
    assert isinstance(info.value, ValueError)
    assert isinstance(info.value, niasa.NiasaError)


def test_stage_replace_and_defaults() -> None:
    s = niasa.Stage.als130h()
    assert s.replace(substeps=16).substeps == 16
    assert s.friction == niasa.Dahl(8.66e6, 0.64)
    assert s.encoder_resolution == pytest.approx(4e-6 / 65536)
    assert 0.00625 < s.friction.fc / s.force_limit < 0.0125


def test_current_loop_bandwidth_lags_the_command() -> None:
    """A first-order current loop: after a command step the current follows 1 - exp(-2π f t)."""
    stage = niasa.Stage.als130h(noise=False, friction=None, current_bandwidth=1000.0)
    pid = niasa.Pid(kp=1e4, ki=0.0, kd=0.0)
    start = niasa.Start(position=0.0)
    tr = niasa.simulate(stage, pid, np.full(40, 1e-6), 40 / 8000, start=start)
    # Command computed at sample 0 (kp * 1 µm) is applied from sample 1 through the lag.
    i_cmd = tr.control[0] / stage.force_constant
    expected = i_cmd * (1 - np.exp(-2 * np.pi * 1000.0 * stage.period))
    assert tr.current[2] == pytest.approx(expected, rel=1e-3)
    ideal = niasa.simulate(
        stage.replace(current_bandwidth=None), pid, np.full(40, 1e-6), 40 / 8000, start=start
    )
    assert ideal.current[1] == pytest.approx(i_cmd)


def test_injection_adds_to_the_controller_output():
    stage = niasa.Stage.als130h(noise=False).replace(friction=None)
    pid = niasa.tunings.factory(stage)
    n = 4000
    base = niasa.simulate(stage, pid, np.zeros(n), n / stage.sample_rate)
    zero = niasa.simulate(stage, pid, np.zeros(n), n / stage.sample_rate, injection=np.zeros(n))
    np.testing.assert_array_equal(base.position, zero.position)
    # A constant 0.5 N at the controller output: the integrator ends up holding -0.5 N and
    # the current returns to zero; the control channel excludes the injection.
    push = niasa.simulate(stage, pid, np.zeros(n), n / stage.sample_rate, injection=np.full(n, 0.5))
    assert push.integrator[-1] == pytest.approx(-0.5, rel=1e-3)
    assert abs(push.current[-1]) < 1e-3
    assert push.control[-1] == pytest.approx(-0.5, rel=1e-3)
    with pytest.raises(niasa.ParameterError, match="injection"):
        niasa.simulate(stage, pid, np.zeros(n), n / stage.sample_rate, injection=np.zeros(3))
