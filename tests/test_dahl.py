"""Dahl friction: the exact displacement update against an independent ODE solution of eq. 3."""

from __future__ import annotations

import itertools

import niasa
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp

SIGMA, FC = 8.66e6, 0.64
A, F, LAM = 1e-6, 8.0, 3.0  # Fig. 1 / Fig. 7 style decaying sinusoid: 1 µm, 8 Hz, 3 1/s


def _x(t):
    return A * np.exp(-LAM * t) * np.sin(2 * np.pi * F * t)


def _v(t):
    w = 2 * np.pi * F
    return A * np.exp(-LAM * t) * (w * np.cos(w * t) - LAM * np.sin(w * t))


def _ivp_force(shape: float, t_end: float) -> tuple[np.ndarray, np.ndarray]:
    """Eq. 3 in time, dF/dt = σ (1 - F/Fc sgn ẋ)^i ẋ, solved segment by segment between
    velocity reversals (where sgn ẋ is constant and the ODE smooth) with tight tolerances."""
    w = 2 * np.pi * F
    # ẋ = 0 where tan(wt) = w/λ.
    first = np.arctan(w / LAM) / w
    reversals = [r for r in first + np.arange(0, 40) * np.pi / w if r < t_end]
    edges = [0.0, *reversals, t_end]
    ts, fs = [], []
    f0 = 0.0
    for a, b in itertools.pairwise(edges):
        s = np.sign(_v(0.5 * (a + b)))

        def rhs(t, f, s=s):
            return SIGMA * np.clip(1.0 - f / FC * s, 0.0, None) ** shape * _v(t)

        tt = np.linspace(a, b, 200)
        sol = solve_ivp(rhs, (a, b), [f0], t_eval=tt, method="DOP853", rtol=1e-12, atol=1e-14)
        assert sol.success
        ts.append(tt)
        fs.append(sol.y[0])
        f0 = sol.y[0, -1]
    return np.concatenate(ts), np.concatenate(fs)


@pytest.mark.parametrize("shape", [1.0, 2.0])
def test_exact_update_matches_solve_ivp(shape: float) -> None:
    t, f_ref = _ivp_force(shape, 0.6)
    f = niasa.Dahl(SIGMA, FC, shape).force(_x(t))
    assert np.max(np.abs(f - f_ref)) / FC <= 1e-6
    # The path reverses many times and the loops close towards the origin (Fig. 1).
    assert np.max(np.abs(f)) > 0.9 * FC


def test_force_is_independent_of_sampling_along_monotone_segments() -> None:
    """Exact over displacement: one big step equals many small ones."""
    d = niasa.Dahl(SIGMA, FC)
    coarse = d.force(np.array([0.0, 300e-9]))[-1]
    fine = d.force(np.linspace(0.0, 300e-9, 10001))[-1]
    assert coarse == pytest.approx(fine, rel=1e-12)
    assert coarse == pytest.approx(FC * (1 - np.exp(-SIGMA * 300e-9 / FC)), rel=1e-12)


@settings(max_examples=200, deadline=None)
@given(
    st.lists(st.floats(-1e-5, 1e-5, allow_nan=False), min_size=1, max_size=200),
    st.floats(0.1, 3.0),
    st.floats(-1.0, 1.0),
)
def test_force_never_exceeds_coulomb(path: list[float], shape: float, frac: float) -> None:
    d = niasa.Dahl(SIGMA, FC, shape)
    f = d.force(np.cumsum(path), f0=frac * FC)
    assert np.all(np.isfinite(f))
    assert np.all(np.abs(f) <= FC * (1 + 1e-12))


def test_bad_parameters_name_the_parameter_and_unit() -> None:
    with pytest.raises(niasa.ParameterError, match=r"sigma.*N/m"):
        niasa.Dahl(-1.0, FC)
    with pytest.raises(ValueError, match=r"fc.*N"):
        niasa.Dahl(SIGMA, 0.0)
    with pytest.raises(niasa.ParameterError, match=r"f0"):
        niasa.Dahl(SIGMA, FC).force([0.0, 1e-9], f0=2 * FC)
    with pytest.raises(niasa.ParameterError, match=r"path\[1\]"):
        niasa.Dahl(SIGMA, FC).force([0.0, np.nan])
