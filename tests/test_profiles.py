"""Point-to-point profiles through the Python API: the snap limit (a moving-average window on
the jerk-limited plan), checked against an independent quadrature. The plan's own limits and
end state are tested in niasa-core (``crates/niasa-core/src/profile.rs``)."""

from __future__ import annotations

import niasa
import numpy as np
import pytest
from scipy.integrate import quad

JERK, SNAP = 2000.0, 4e5


def test_snap_limit_is_the_window_mean_of_the_jerk_limited_move() -> None:
    """Fails if the snap-limited position is not ``(1/w) ∫_{t−w}^{t} p dτ`` of the jerk-limited
    move with ``w = 2 jerk/snap`` (scipy quadrature), its velocity and acceleration are not the
    window's differences, the move is not ``w`` longer, or a limit is exceeded."""
    base = niasa.profiles.point_to_point(5e-3, 10.0, 0.2, JERK)
    move = niasa.profiles.point_to_point(5e-3, 10.0, 0.2, JERK, snap=SNAP)
    w = 2 * JERK / SNAP
    assert move.duration == pytest.approx(base.duration + w, abs=1e-12)
    t = np.linspace(0.0, move.duration, 37)
    p, v, a = move.sample(t)
    for tk, pk, vk, ak in zip(t, p, v, a, strict=True):
        p_base = lambda s: base.sample(np.array([s]))[0][0]  # noqa: E731
        mean = quad(p_base, tk - w, tk, epsabs=0.0, epsrel=1e-12, limit=500)[0] / w
        assert pk == pytest.approx(mean, rel=1e-10, abs=1e-18)
        ends = base.sample(np.array([tk - w, tk]))
        assert vk == pytest.approx((ends[0][1] - ends[0][0]) / w, abs=1e-12)
        assert ak == pytest.approx((ends[1][1] - ends[1][0]) / w, abs=1e-9)
    fine = np.linspace(0.0, move.duration, 40001)
    _, vf, af = move.sample(fine)
    jerk = np.diff(af) / np.diff(fine)
    snap = np.diff(jerk) / np.diff(fine[1:])
    assert np.max(np.abs(vf)) <= 0.2 * (1 + 1e-12) and np.max(np.abs(af)) <= 10.0 * (1 + 1e-12)
    assert np.max(np.abs(jerk)) <= JERK * (1 + 1e-6)
    assert np.max(np.abs(snap)) <= SNAP * (1 + 1e-3)
    assert move.sample(np.array([move.duration]))[0][0] == 5e-3


def test_no_snap_is_todays_move_and_a_bad_snap_is_named() -> None:
    """Fails if ``snap=None`` changes the move, or a snap limit without a jerk limit, or a
    non-positive snap, is accepted or not named with its unit."""
    t = np.linspace(0.0, 0.2, 999)
    a = niasa.profiles.point_to_point(5e-3, 10.0, None, JERK)
    b = niasa.profiles.point_to_point(5e-3, 10.0, None, JERK, snap=None)
    assert all(np.array_equal(x, y) for x, y in zip(a.sample(t), b.sample(t), strict=True))
    with pytest.raises(niasa.ParameterError, match=r"snap.*m/s\^4.*jerk limit"):
        niasa.profiles.point_to_point(5e-3, 10.0, snap=SNAP)
    for bad in (0.0, -1.0, float("nan")):
        with pytest.raises(niasa.ParameterError, match="snap"):
            niasa.profiles.point_to_point(5e-3, 10.0, jerk=JERK, snap=bad)
