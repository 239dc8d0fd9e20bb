"""Figures a reader can trust (issue 10, item 7): what each plot draws, read back from the axes."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

import dataclasses

import matplotlib.pyplot as plt
import numpy as np
import pytest
from niasa.frequency import linear_loop
from niasa.loop import LoopTransmission
from niasa.reproduce import exp_loops
from niasa.reproduce.context import Context


@pytest.fixture(autouse=True)
def _close_figures():
    yield
    plt.close("all")


@pytest.fixture(scope="module")
def quick_ctx(tmp_path_factory) -> Context:
    return Context(tmp_path_factory.mktemp("figures"), quick=True, progress=False)


def _legend_inside_data(ax) -> bool:
    """Whether ``ax``'s legend box overlaps the axes' data area."""
    fig = ax.figure
    fig.canvas.draw()
    leg = ax.get_legend().get_window_extent()
    box = ax.get_window_extent()
    return leg.x0 < box.x1 and leg.x1 > box.x0 and leg.y0 < box.y1 and leg.y1 > box.y0


# -- Bode phase ------------------------------------------------------------------------------


def _synthetic(big_l: np.ndarray, f: np.ndarray) -> LoopTransmission:
    one = np.ones_like(f)
    return LoopTransmission(f, big_l, one, 0 * one, None, 10e3, "synthetic")


def test_anchored_phase_takes_the_half_turn_the_right_way() -> None:
    """A phase that falls by 181° between two grid points: plain unwrapping takes the +179°
    step and ends a turn high; anchoring on the reference at the top takes it as a fall."""
    true = np.array([-100.0, -90.0, -80.0, -261.0, -280.0, -300.0])
    f = np.geomspace(10, 1000, true.size)
    lt = _synthetic(np.exp(1j * np.deg2rad(true)), f)
    assert lt.phase_deg[-1] == pytest.approx(60.0)  # what plain unwrapping does
    ref = _synthetic(np.exp(1j * np.deg2rad(np.linspace(-200, -300, 50))), np.geomspace(5, 2e3, 50))
    np.testing.assert_allclose(lt.anchored_phase_deg(ref), true, atol=1e-9)
    np.testing.assert_allclose(lt.anchored_phase_deg(None), lt.phase_deg)
    with pytest.raises(ValueError, match="does not cover"):
        lt.anchored_phase_deg(_synthetic(ref.L[:10], ref.freqs[:10]))


def test_fig5_phase_has_no_wrapped_turn_on_the_quick_grid(quick_ctx) -> None:
    """The quick Fig. 5 family as the report draws it: every curve starts near the others at
    1 Hz, ends on the linear loop at the top of the sweep (inertia dominates there), steps by
    less than 200° between neighbouring points (no ±360° wrap) and never rises by more than
    120° (the phase falls across a resonance; plain unwrapping makes it rise by 178° at
    0.078 % drive)."""
    ctx = quick_ctx
    assert ctx.counts.sweep_frequencies == 16
    lin = dataclasses.replace(
        linear_loop(ctx.stage, ctx.factory, np.geomspace(5.0, 3000.0, 400)), label="linear"
    )
    family = [exp_loops._sweep(ctx, ctx.factory, d, f"{d:g}") for d in exp_loops.DRIVES]
    _, m, p = exp_loops.bode_figure(family, "Fig. 5", reference=lin)
    drawn = [line for line in p.get_lines() if len(line.get_xdata()) == 16]
    assert len(drawn) == len(family)
    top = np.interp(np.log(2000.0), np.log(lin.freqs), lin.phase_deg)
    starts = []
    for line, lt in zip(drawn, family, strict=True):
        ph = np.asarray(line.get_ydata())
        steps = np.diff(ph)
        assert np.all(np.abs(steps) < 200.0), (lt.label, ph)
        assert ph[-1] == pytest.approx(top, abs=30.0), (lt.label, ph)
        assert np.all(steps < 120.0), (lt.label, ph)
        starts.append(ph[0])
    assert np.ptp(starts) < 30.0 and -360.0 < min(starts) and max(starts) <= 0.0
    assert not _legend_inside_data(m)
