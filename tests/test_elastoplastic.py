"""Elastoplastic plant friction: checked against scipy's Radau, its elastic pre-sliding, its
virgin-curve match to Dahl, and the absence of drift that is its reason to exist.

niasa-core integrates the deflection exactly in its elastic and sliding pieces and implicitly
over the transition (``crates/niasa-core/src/friction/elastoplastic.rs``); here the same closed
loop is integrated by scipy's Radau at tight tolerances, with the model's ODE written out
independently (Dupont et al., IEEE TAC 47(5), 2002).
"""

from __future__ import annotations

import niasa
import numpy as np
import pytest
from niasa.friction.elastoplastic import MATCH_BREAKAWAY, MATCH_STIFFNESS
from radau_loop import substep_errors
from scipy.integrate import solve_ivp

MASS = 1.8
SIGMA0 = 8.66e6
CRITICAL = float(np.sqrt(SIGMA0 * MASS))
MODEL = niasa.Elastoplastic(SIGMA0, CRITICAL, 0.0, 0.64, 0.8, 1e-3, 0.5 * 0.64 / SIGMA0)
DAHL = niasa.Dahl(SIGMA0, 0.64)


def _alpha(z: float, v: float, m: niasa.Elastoplastic) -> float:
    """The paper's α(z, v), written out."""
    z_ss = np.sign(v) * (m.fc + (m.fs - m.fc) * np.exp(-((v / m.vs) ** 2))) / m.sigma0
    if np.sign(v) != np.sign(z):
        return 0.0
    a = abs(z)
    if a <= m.z_ba:
        return 0.0
    if a >= abs(z_ss):
        return 1.0
    zm = abs(z_ss)
    return 0.5 * np.sin(np.pi * (a - (zm + m.z_ba) / 2) / (zm - m.z_ba)) + 0.5


def _dz(z: float, v: float, m: niasa.Elastoplastic) -> float:
    if v == 0.0:
        return 0.0
    z_ss = np.sign(v) * (m.fc + (m.fs - m.fc) * np.exp(-((v / m.vs) ** 2))) / m.sigma0
    return v * (1.0 - _alpha(z, v, m) * z / z_ss)


@pytest.mark.slow
def test_closed_loop_converges_to_radau_through_reversals() -> None:
    """Fails if the substep update of the deflection (elastic, transition or sliding piece) or
    its micro-damping is wrong: a decaying 2 µm sinusoid under the factory PID (reversals,
    breakaway and sliding each cycle) must converge to Radau as the substeps grow."""
    errors = substep_errors(MODEL, lambda z, v: _dz(z, v, MODEL))
    assert errors[64] < errors[16] < errors[4], errors
    assert errors[4] < 5e-10 and errors[64] < 5e-11, errors


def test_force_along_a_path_matches_the_ode() -> None:
    """Fails if ``force`` (exact pieces plus implicit transition, velocity held per interval)
    departs from an independent fine integration of the paper's ODE along the same motion."""
    m = niasa.Elastoplastic(SIGMA0, 0.0, 0.0, 0.64, 0.8, 1e-3, 0.5 * 0.64 / SIGMA0)
    t = np.linspace(0.0, 0.02, 801)
    x = 400e-9 * np.sin(2 * np.pi * 75 * t)
    got = m.force(t, x)
    z, want = 0.0, [0.0]
    for k in range(1, t.size):
        v = (x[k] - x[k - 1]) / (t[k] - t[k - 1])
        sol = solve_ivp(
            lambda _t, y, v=v: [_dz(y[0], v, m)],
            (t[k - 1], t[k]),
            [z],
            method="Radau",
            rtol=1e-11,
            atol=1e-18,
        )
        z = float(sol.y[0, -1])
        want.append(m.sigma0 * z)
    assert np.max(np.abs(got - np.array(want))) < 2e-3 * m.fc


def test_below_breakaway_it_is_a_spring_with_closed_loops() -> None:
    """Fails if the pre-sliding drift is not switched off below z_ba (the model's point): any
    oscillation inside the elastic range returns the force to its value exactly."""
    m = niasa.Elastoplastic(SIGMA0, 0.0, 0.0, 0.64, 0.8, 1e-3, MODEL.z_ba)
    t = np.linspace(0.0, 1.0, 20001)
    x = 10e-9 + 5e-9 * np.sin(2 * np.pi * 50 * t)
    f = m.force(t, x, z0=10e-9)
    np.testing.assert_allclose(f, m.sigma0 * x, rtol=0, atol=1e-9)


def test_sliding_reaches_the_stribeck_curve() -> None:
    for v in (2e-4, 5e-3, 0.05):
        t = np.linspace(0.0, 0.01, 2001)
        assert MODEL.force(t, v * t)[-1] == pytest.approx(float(MODEL.g(v)), rel=1e-9)
        assert MODEL.force(t, -v * t)[-1] == pytest.approx(-float(MODEL.g(v)), rel=1e-9)


def test_matching_bounds_the_virgin_curve_error() -> None:
    """Fails if ``matching`` or its stated 7.0 % virgin-curve error is wrong (or loose)."""
    m = niasa.Elastoplastic.matching(DAHL)
    assert m.sigma0 == MATCH_STIFFNESS * DAHL.sigma and m.fs == m.fc == DAHL.fc
    assert m.z_ba == pytest.approx(MATCH_BREAKAWAY * m.fc / m.sigma0)
    x = np.linspace(0.0, 12 * DAHL.fc / DAHL.sigma, 6001)
    t = np.linspace(0.0, 1.0, x.size)  # slow: quasi-static
    worst = np.max(np.abs(m.force(t, x) - DAHL.force(x))) / DAHL.fc
    assert 0.06 < worst < 0.071, worst


def test_scaled_keeps_the_breakaway_share() -> None:
    s = MODEL.scaled(2.0, 0.5)
    assert s.z_ba * s.sigma0 / s.fc == pytest.approx(MODEL.z_ba * MODEL.sigma0 / MODEL.fc)
    assert s.sigma1 == pytest.approx(MODEL.sigma1 * np.sqrt(2.0))


def test_bad_parameters_name_themselves() -> None:
    with pytest.raises(niasa.ParameterError, match="z_ba"):
        niasa.Elastoplastic(SIGMA0, 0.0, 0.0, 0.64, 0.8, 1e-3, 1e-6)
    with pytest.raises(niasa.ParameterError, match="fs"):
        niasa.Elastoplastic(SIGMA0, 0.0, 0.0, 0.64, 0.5, 1e-3, 0.0)
    with pytest.raises(niasa.ParameterError, match="z_ba"):
        niasa.Elastoplastic(SIGMA0, 0.0, 0.0, 0.64, 0.8, 1e-3, -1e-9)
    with pytest.raises(niasa.ParameterError, match="t"):
        MODEL.force([0.0, 0.0], [0.0, 1e-9])
