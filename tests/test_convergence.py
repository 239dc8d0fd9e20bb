"""Substep convergence of the plant integration on the default stage."""

from __future__ import annotations

import niasa
import numpy as np
import pytest

TOLS = np.array([3, 5, 10, 20, 50, 100]) * 1e-9
MOVE = niasa.profiles.point_to_point(5e-3, 1.0)


@pytest.mark.parametrize("with_niasa", [False, True])
def test_default_substeps_agree_with_four_times_as_many(with_niasa: bool) -> None:
    """Settling times (5 mm step, ±3…100 nm) at the default count and at 4× agree within 1 %.

    Noise is off: settling time is a threshold crossing, and with noise a sub-nanometre change
    can move one crossing by a whole dither period; the trajectory difference itself is below
    a nanometre (next test).
    """
    times = []
    for factor in (1, 4):
        base = niasa.Stage.als130h(noise=False)
        stage = base.replace(substeps=base.substeps * factor)
        pid = niasa.tunings.factory(stage)
        ctrl = niasa.tunings.niasa_for(pid) if with_niasa else pid
        times.append(niasa.simulate(stage, ctrl, MOVE, 0.8).settling_time(TOLS))
    assert np.all(np.isfinite(times))
    np.testing.assert_allclose(times[0], times[1], rtol=0.01)


def test_trajectory_converges_with_substeps() -> None:
    """Max position difference to a 64-substep reference shrinks as substeps grow, and is
    below a nanometre at the default count, noise on (same seed)."""
    diffs = {}
    ref = None
    for n in (64, 1, 4, 16):
        stage = niasa.Stage.als130h(substeps=n, encoder_resolution=0.0)
        ctrl = niasa.tunings.niasa_for(niasa.tunings.factory(stage))
        pos = niasa.simulate(stage, ctrl, MOVE, 0.3, seed=1).position
        if ref is None:
            ref = pos
        else:
            diffs[n] = np.max(np.abs(pos - ref))
    assert diffs[16] < diffs[4] < diffs[1]
    assert diffs[niasa.Stage.als130h().substeps] < 1e-9
