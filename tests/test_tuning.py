"""PID loop shaping (issue 4): presets meet their targets on the discrete loop; `linear_loop`
agrees with python-control's frequency response of the same discrete loop; unreachable targets
fail naming the argument."""

from __future__ import annotations

import control
import niasa
import numpy as np
import pytest
from niasa.frequency import closed_loop_poles

STAGE = niasa.Stage.als130h()
GRID = np.geomspace(1.0, 3900.0, 3000)


def _control_loop(stage: niasa.Stage, pid: niasa.Pid) -> control.TransferFunction:
    """The discrete loop C(z) P(z) z^-d built with python-control alone."""
    t = stage.period
    rigid = control.ss(
        [[0, 1], [0, -stage.viscous / stage.mass]], [[0], [1 / stage.mass]], [[1, 0]], 0
    )
    plant = control.tf(control.c2d(rigid, t, method="zoh"))
    z = control.tf([1, 0], [1], t)
    alpha = np.exp(-2 * np.pi * pid.derivative_cutoff * t)
    pid_tf = pid.kp + pid.ki * t * z / (z - 1) + pid.kd * (1 - alpha) / t * (z - 1) / (z - alpha)
    return pid_tf * plant * z ** (-stage.delay_samples)


@pytest.mark.parametrize(
    ("preset", "fc", "pm"), [("factory", 100.0, 35.0), ("high_performance", 315.0, 50.0)]
)
def test_presets_meet_their_targets_on_the_discrete_loop(preset: str, fc: float, pm: float) -> None:
    pid = getattr(niasa.tunings, preset)(STAGE)
    lt = niasa.linear_loop(STAGE, pid, GRID)
    assert lt.crossover_hz == pytest.approx(fc, rel=0.03)
    assert lt.phase_margin_deg == pytest.approx(pm, abs=2.0)
    assert [c.direction for c in lt.crossovers] == ["down"]  # one crossover: the bandwidth
    assert pid.ki == pytest.approx(pid.kp / niasa.tunings.TAU_D)  # kI = kP / tau_d
    assert np.max(np.abs(closed_loop_poles(STAGE, pid))) < 1.0
    if preset == "high_performance":
        assert pid.kaff == STAGE.mass


@pytest.mark.parametrize(
    ("fc", "pm", "ti"), [(50.0, 30.0, 0.01), (200.0, 45.0, 0.02), (450, 35, 0.01)]
)
def test_tune_hits_arbitrary_targets(fc: float, pm: float, ti: float) -> None:
    pid = niasa.Pid.tune(STAGE, fc, pm, integral_time=ti)
    lt = niasa.linear_loop(STAGE, pid, GRID)
    assert lt.crossover_hz == pytest.approx(fc, rel=2e-3)
    assert lt.phase_margin_deg == pytest.approx(pm, abs=0.1)
    assert pid.ki == pytest.approx(pid.kp / ti)


def test_linear_loop_agrees_with_python_control() -> None:
    for pid in (niasa.tunings.factory(STAGE), niasa.tunings.high_performance(STAGE)):
        ours = niasa.linear_loop(STAGE, pid, GRID)
        theirs = _control_loop(STAGE, pid)
        ref = np.asarray(theirs(np.exp(2j * np.pi * GRID * STAGE.period)))
        # 1e-5: python-control holds the loop as polynomials with a triple root at z = 1 (its
        # ZOH plant is off by 6e-8, its evaluation near z = 1 by 3e-6 at 1 Hz); ours is the
        # state-space form, exact to rounding against T²/2m (z+1)/(z-1)².
        np.testing.assert_allclose(ours.L, ref, rtol=1e-5)
        fr = control.frequency_response(theirs, 2 * np.pi * GRID)
        np.testing.assert_allclose(np.abs(ours.L), fr.magnitude, rtol=1e-5)
        closed = control.feedback(theirs, 1)
        np.testing.assert_allclose(
            np.sort(np.abs(closed_loop_poles(STAGE, pid))),
            np.sort(np.abs(closed.poles())),
            rtol=1e-5,
        )


def test_linear_loop_of_niasa_is_its_base_pid() -> None:
    pid = niasa.tunings.high_performance(STAGE)
    a = niasa.linear_loop(STAGE, pid, GRID[:50])
    b = niasa.linear_loop(STAGE, niasa.tunings.niasa_for(pid, 8e6), GRID[:50])
    np.testing.assert_array_equal(a.L, b.L)


def test_unreachable_margin_says_the_best_achievable_one() -> None:
    with pytest.raises(niasa.ParameterError, match="best achievable margin") as err:
        niasa.Pid.tune(STAGE, 315.0, 70.0)
    assert err.value.parameter == "phase_margin_deg"
    best = float(str(err.value).rsplit(": ", 1)[1].split()[0])
    assert 50.0 < best < 70.0
    niasa.Pid.tune(STAGE, 315.0, best - 0.1)  # the reported best is achievable


def test_unreachable_crossover_says_the_highest_reachable_one() -> None:
    with pytest.raises(niasa.ParameterError, match="highest crossover") as err:
        niasa.Pid.tune(STAGE, 1500.0, 30.0)
    assert err.value.parameter == "crossover_hz"
    top = float(str(err.value).rsplit("about ", 1)[1].split()[0])
    niasa.Pid.tune(STAGE, 0.98 * top, 30.0)


def test_target_that_is_not_the_bandwidth_is_refused() -> None:
    # A very short integral time puts a second crossing below 100 Hz: the solution would have
    # |L| = 1 at 100 Hz, but not as its bandwidth.
    with pytest.raises(niasa.ParameterError, match="not a loop with that bandwidth") as err:
        niasa.Pid.tune(STAGE, 100.0, 20.0, integral_time=5e-4)
    assert err.value.parameter == "integral_time"
    with pytest.raises(niasa.ParameterError, match="unstable") as err:
        niasa.Pid.tune(STAGE, 100.0, 35.0, integral_time=5e-4)
    assert err.value.parameter == "integral_time"


@pytest.mark.parametrize(
    ("args", "kwargs", "name"),
    [
        ((4000.0, 35.0), {}, "crossover_hz"),
        ((5000.0, 35.0), {}, "crossover_hz"),
        ((-1.0, 35.0), {}, "crossover_hz"),
        ((100.0, 0.0), {}, "phase_margin_deg"),
        ((100.0, 95.0), {}, "phase_margin_deg"),
        ((100.0, float("nan")), {}, "phase_margin_deg"),
        ((100.0, 35.0), {"integral_time": 0.0}, "integral_time"),
        ((100.0, 35.0), {"derivative_cutoff": 4000.0}, "derivative_cutoff"),
    ],
)
def test_bad_tuning_input_names_the_argument(args: tuple, kwargs: dict, name: str) -> None:
    with pytest.raises(niasa.ParameterError) as err:
        niasa.Pid.tune(STAGE, *args, **kwargs)
    assert err.value.parameter == name
    assert name in str(err.value)
