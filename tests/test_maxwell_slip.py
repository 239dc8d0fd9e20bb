"""Maxwell-slip plant friction: exact elastic-slip elements, return-point memory, Dahl matching,
and its use everywhere a friction model goes (simulate, campaigns, variation)."""

from __future__ import annotations

import niasa
import numpy as np
import pytest

DAHL = niasa.Dahl(8.66e6, 0.64)
MS = niasa.MaxwellSlip.matching(DAHL, elements=8)


def _reference_force(ms: niasa.MaxwellSlip, path: np.ndarray) -> np.ndarray:
    """The elements written out here: each deflection follows the motion, clipped at f/k."""
    k, f = np.array(ms.stiffness), np.array(ms.slip_force)
    w, d = f / k, np.zeros(k.size)
    out = np.empty(path.size)
    prev = path[0]
    for j, x in enumerate(path):
        d = np.clip(d + (x - prev), -w, w)
        prev = x
        out[j] = float(np.sum(k * d))
    return out


def test_force_matches_the_elements_written_out() -> None:
    rng = np.random.default_rng(3)
    path = np.cumsum(rng.normal(0.0, 20e-9, 3000))
    assert np.allclose(MS.force(path), _reference_force(MS, path), rtol=0, atol=1e-12)


def test_closing_an_inner_loop_returns_the_force_and_dahl_does_not() -> None:
    legs = [(0.0, 200e-9), (200e-9, 120e-9), (120e-9, 200e-9)]
    path = np.concatenate([np.linspace(a, b, 200, endpoint=False) for a, b in legs] + [[200e-9]])
    f_ms, f_dahl = MS.force(path), DAHL.force(path)
    assert f_ms[-1] == pytest.approx(f_ms[200], abs=1e-12)  # back at 200 nm: same force
    assert abs(f_dahl[-1] - f_dahl[200]) > 0.01 * DAHL.fc  # Dahl forgets the loop's start


def test_matching_has_dahls_stiffness_and_saturation() -> None:
    assert sum(MS.stiffness) == pytest.approx(DAHL.sigma, rel=1e-12)
    assert MS.force_bound == pytest.approx(DAHL.fc, rel=1e-12)
    x = np.linspace(0.0, 1e-6, 4001)
    worst = np.max(np.abs(MS.force(x) - DAHL.force(x)))
    assert worst <= 0.035 * DAHL.fc  # the stated bound for 8 elements
    with pytest.raises(niasa.ParameterError, match="elements"):
        niasa.MaxwellSlip.matching(DAHL, elements=0)


def test_vibration_hardly_walks_the_stage_where_dahl_drifts() -> None:
    """Where Dahl and LuGre walk on under a constant force with vibration (tests/test_lugre.py),
    return-point memory closes the vibration loops: the undamped elements' ringing leaves a
    residual creep below 1 % of Dahl's drift."""
    t = np.arange(round(3.0 * 8000.0)) / 8000.0
    force = np.minimum(t / 0.5, 1.0) * 0.3 * DAHL.fc
    force += 0.1 * DAHL.fc * np.sin(2 * np.pi * 50 * t) * (t > 0.5)
    walk = {}
    for name, model in (("Dahl", DAHL), ("Maxwell-slip", MS)):
        stage = niasa.Stage.als130h(noise=False, friction=model, encoder_resolution=0.0)
        pid = niasa.Pid(0.0, 0.0, 0.0)
        tr = niasa.simulate(stage, pid, np.zeros(t.size), t.size / 8000.0, injection=force)
        # Same phase of the 50 Hz vibration, 99 cycles apart.
        walk[name] = abs(tr.position[round(2.98 * 8000)] - tr.position[8000])
    assert walk["Dahl"] > 1e-6
    assert walk["Maxwell-slip"] < 0.01 * walk["Dahl"], walk


def test_campaign_on_a_maxwell_slip_plant_records_the_drawn_scales() -> None:
    stage = niasa.Stage.als130h(friction=MS)
    pid = niasa.tunings.factory(stage)
    res = niasa.campaign(
        stage,
        {"PID": pid, "PID+NIASA": niasa.tunings.niasa_for(pid)},
        niasa.profiles.point_to_point(1e-3, 1.0),
        niasa.StepPattern(up=2, back=2, passes=2),
        record=0.3,
        in_position_window=0.05,
        seed=2,
        progress=False,
    )
    assert {"stiffness_scale", "force_scale"} <= set(res.steps.columns)
    assert "sigma" not in res.steps.columns
    scales = res.steps[["stiffness_scale", "force_scale"]].to_numpy()
    assert np.all(scales > 0) and np.std(scales[:, 0]) > 0.05  # Table 2's spread, relative
    assert np.isfinite(res.steps["settling_100nm"]).all()
    # Dahl keeps its columns: the drawn parameters themselves.
    dahl_res = niasa.campaign(
        niasa.Stage.als130h(),
        {"PID": pid},
        niasa.profiles.point_to_point(1e-3, 1.0),
        niasa.StepPattern(up=1, back=1, passes=1),
        record=0.3,
        in_position_window=0.05,
        progress=False,
    )
    assert {"sigma", "fc"} <= set(dahl_res.steps.columns)


def test_every_model_scales_and_validates() -> None:
    lugre = niasa.LuGre(8.66e6, 1000.0, 0.0, 0.64, 0.8, 1e-3)
    for model in (DAHL, lugre, MS):
        scaled = model.scaled(1.5, 0.5)
        assert type(scaled) is type(model)
        assert scaled.force_bound == pytest.approx(0.5 * model.force_bound)
    assert lugre.scaled(4.0, 1.0).sigma1 == pytest.approx(2.0 * lugre.sigma1)
    with pytest.raises(niasa.ParameterError, match="slip_force"):
        niasa.MaxwellSlip((1.0, 2.0), (1.0,))
    with pytest.raises(niasa.ParameterError, match="friction"):
        niasa.Stage.als130h(friction="Dahl")
