"""LuGre plant friction: checked against scipy's implicit solver, stiction, and its known drift.

niasa-core integrates the bristle state exactly over each substep for the substep's velocity and
gives the micro-damping the substep's mean rate (see ``crates/niasa-core/src/friction/lugre.rs``);
here the same closed loop is integrated by scipy's Radau at tight tolerances, with the LuGre ODE
written out independently.
"""

from __future__ import annotations

import niasa
import numpy as np
import pytest
from radau_loop import stage_for, substep_errors

MASS = 1.8
SIGMA0 = 8.66e6
CRITICAL = float(np.sqrt(SIGMA0 * MASS))  # sigma1 = sqrt(sigma0 m) ≈ 3,950 N·s/m, the hard case
MODEL = niasa.LuGre(SIGMA0, CRITICAL, 0.0, 0.64, 0.8, 1e-3)


def _dz(z: float, v: float, model: niasa.LuGre) -> float:
    """LuGre's bristle rate, written out: z' = v − σ0 |v| z / g(v)."""
    g = model.fc + (model.fs - model.fc) * np.exp(-((v / model.vs) ** 2))
    return v - model.sigma0 * abs(v) * z / g


@pytest.mark.slow
def test_closed_loop_converges_to_radau_through_reversals() -> None:
    """A decaying 2 µm sinusoid (reversals every 25 ms) under the factory PID, micro-damping at
    sqrt(sigma0 m): the error against Radau falls with the substeps and is sub-nanometre."""
    errors = substep_errors(MODEL, lambda z, v: _dz(z, v, MODEL))
    assert errors[64] < errors[16] < errors[4], errors
    # First order in the substep (0.25 nm at 4, 16 pm at 64 when written).
    assert errors[4] < 5e-10 and errors[64] < 3e-11, errors


def test_breakaway_near_the_stiction_level_under_a_slow_force_ramp() -> None:
    stage, pid = stage_for(MODEL), niasa.Pid(0.0, 0.0, 0.0)
    t = np.arange(round(1.2 * stage.sample_rate)) * stage.period
    force = 1.0 * t  # 1 N/s
    tr = niasa.simulate(stage, pid, np.zeros(t.size), t[-1] + stage.period, injection=force)
    k = int(np.argmax(np.abs(tr.position) > 1e-6))  # slid a micrometre
    assert k > 0
    assert MODEL.fs <= force[k] <= 1.03 * MODEL.fs, force[k]
    # Well above the Coulomb level: the ramp had to overcome stiction, not fc.
    assert force[k] > 1.2 * MODEL.fc


@pytest.mark.parametrize("fraction", [0.3, 0.6])
def test_quasi_static_displacement_has_the_known_plastic_part(fraction: float) -> None:
    """Loading slowly to a constant F < fs, dz/dx = 1 - sigma0 z / fs, so the stage comes to rest
    at x = -(fs/sigma0) ln(1 - F/fs), beyond the bristles' elastic F/sigma0."""
    stage, pid = stage_for(MODEL), niasa.Pid(0.0, 0.0, 0.0)
    force_level = fraction * MODEL.fs
    t = np.arange(round(2.0 * stage.sample_rate)) * stage.period
    force = np.minimum(t / 0.5, 1.0) * force_level
    tr = niasa.simulate(stage, pid, np.zeros(t.size), t[-1] + stage.period, injection=force)
    expected = -(MODEL.fs / MODEL.sigma0) * np.log(1.0 - force_level / MODEL.fs)
    assert tr.position[-1] == pytest.approx(expected, rel=2e-3)
    assert tr.position[-1] > 1.15 * force_level / MODEL.sigma0
    assert abs(tr.position[-1] - tr.position[t.size // 2]) < 1e-12  # at rest: no creep


def test_drift_under_a_constant_sub_breakaway_force_with_vibration() -> None:
    """The known drift of LuGre (and Dahl): a constant force well below breakaway plus a small
    vibration walks the stage on, because the hysteresis loops do not close."""
    stage, pid = stage_for(MODEL), niasa.Pid(0.0, 0.0, 0.0)
    t = np.arange(round(3.0 * stage.sample_rate)) * stage.period
    force = np.minimum(t / 0.5, 1.0) * 0.3 * MODEL.fs
    force += 0.1 * MODEL.fs * np.sin(2 * np.pi * 50 * t) * (t > 0.5)
    tr = niasa.simulate(stage, pid, np.zeros(t.size), t[-1] + stage.period, injection=force)
    x1, x2, x3 = (tr.position[round(s * stage.sample_rate)] for s in (1.0, 2.0, 2.99))
    assert x3 - x2 > 0.5 * (x2 - x1) > 100e-9  # steady walk of hundreds of nm per second


def test_force_along_a_sampled_motion_reaches_the_stribeck_curve() -> None:
    for v in (2e-4, 5e-3, 0.05):
        t = np.linspace(0.0, 0.01, 2001)
        f = MODEL.force(t, v * t)
        assert f[-1] == pytest.approx(float(MODEL.g(v)), rel=1e-9)
        f_back = MODEL.force(t, -v * t)
        assert f_back[-1] == pytest.approx(-float(MODEL.g(v)), rel=1e-9)
    assert MODEL.force([0.0, 1e-3], [0.0, 0.0], z0=2e-8)[0] == pytest.approx(SIGMA0 * 2e-8)


def test_bad_parameters_name_themselves() -> None:
    with pytest.raises(niasa.ParameterError, match="fs"):
        niasa.LuGre(SIGMA0, 0.0, 0.0, 0.64, 0.5, 1e-3)
    with pytest.raises(niasa.ParameterError, match="vs"):
        niasa.LuGre(SIGMA0, 0.0, 0.0, 0.64, 0.8, 0.0)
    with pytest.raises(niasa.ParameterError, match="sigma1"):
        niasa.LuGre(SIGMA0, -1.0, 0.0, 0.64, 0.8, 1e-3)
    with pytest.raises(niasa.ParameterError, match="t"):
        MODEL.force([0.0, 0.0], [0.0, 1e-9])
