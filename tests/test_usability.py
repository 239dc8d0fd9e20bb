"""Usability: reprs and Jupyter views, own stages and controllers in TOML, unit-slip warnings,
interop with python-control and pandas, seeds, install hints, save suffixes, log units."""

from __future__ import annotations

import sys
import warnings

import niasa
import numpy as np
import pytest
from niasa._display import eng, html_table
from niasa.identify import fit_dahl

STAGE = niasa.Stage.als130h(noise=False)
PID = niasa.tunings.factory(STAGE)
DAHL = STAGE.friction
NIASA = niasa.Niasa(PID, tau_d=0.01, sigma_hat=4e6, fc_hat=0.6)

CONTROLLERS = [
    PID,
    PID.replace(derivative_cutoff=None, kvff=1.5, feedforward_timing="sampled"),
    NIASA,
    niasa.FrictionFeedforward(PID, niasa.MaxwellSlip.matching(DAHL, 8), "reference"),
    niasa.FrictionFeedforward(PID, niasa.LuGre(8.66e6, 2000.0, 0.0, 0.64, 0.8, 1e-3), "measured"),
    niasa.DisturbanceObserver.default(PID, 1.8, 100.0),
    niasa.ResetPid.default(PID, DAHL),
    niasa.VariableGainIntegral.default(PID, DAHL, STAGE),
    niasa.Dither.default(PID, DAHL, STAGE.mass),
    niasa.ResetPid(PID, 5e-8, "dwell", dwell=0.01, fraction=0.5),
    niasa.DisturbanceObserver(PID, 1.8, 50.0, "keep", 3, False),
    niasa.Npid.default(PID, DAHL),
    niasa.Higs.default(PID, DAHL),
    niasa.FrictionObserver.default(PID, DAHL),
    niasa.ImpulsiveControl.default(PID, DAHL, STAGE.mass),
]


@pytest.fixture(scope="module")
def trace() -> niasa.Trace:
    return niasa.simulate(STAGE, NIASA, niasa.profiles.point_to_point(5e-3, 1.0), 0.3)


# -- 1. display ------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("value", "unit", "text"),
    [
        (418270.8, "N/m", "418 kN/m"),
        (41827083.5, "N/(m·s)", "41.8 MN/(m·s)"),
        (894.01, "N·s/m", "894 N·s/m"),
        (61.03515625e-12, "m", "61 pm"),
        (0.01, "s", "10 ms"),
        (8000.0, "Hz", "8 kHz"),
        (1.8, "kg", "1.8 kg"),
        (999.96, "N", "1 kN"),
        (0.0, "m", "0 m"),
        (float("nan"), "s", "nan s"),
        (None, "Hz", "None"),
        (-2.5e-9, "m", "-2.5 nm"),
    ],
)
def test_engineering_notation(value: object, unit: str, text: str) -> None:
    assert eng(value, unit) == text


def test_pid_repr_in_engineering_notation() -> None:
    assert repr(PID).startswith("Pid(kp=418 kN/m, ki=41.8 MN/(m·s), kd=894 N·s/m")
    assert "tau_d=10 ms" in repr(NIASA) and "sigma_hat=4 MN/m" in repr(NIASA)


def test_stage_repr_is_short_with_units() -> None:
    r = repr(STAGE)
    assert len(r) < 250 and "mass=1.8 kg" in r and "8.66 MN/m" in r and "61 pm" in r


@pytest.mark.parametrize("obj", [STAGE, DAHL, *CONTROLLERS], ids=lambda o: type(o).__name__)
def test_parameter_objects_have_html_tables(obj: object) -> None:
    h = obj._repr_html_()  # type: ignore[attr-defined]
    assert h.startswith("<div") and "<table" in h and type(obj).__name__ in h
    assert len(repr(obj)) < 400


def test_trace_repr_does_not_dump_arrays(trace: niasa.Trace) -> None:
    r = repr(trace)
    assert len(r) < 200 and "samples" in r and "array" not in r
    assert "<table" in trace._repr_html_() and "position [m]" in trace._repr_html_()


def test_html_table_escapes_and_truncates() -> None:
    h = html_table("<x>", [[i, "<b>"] for i in range(50)], ["a", "b"], max_rows=10)
    assert "&lt;x&gt;" in h and "<b>" not in h and "40 more rows" in h


def test_loop_transmission_display() -> None:
    lin = niasa.linear_loop(STAGE, PID, np.geomspace(1, 3000, 100))
    r = repr(lin)
    assert len(r) < 200 and "crossover 100 Hz" in r and "GM" in r
    assert "<table" in lin._repr_html_()


def test_fit_display() -> None:
    x = 2e-6 * np.sin(np.linspace(0, 6 * np.pi, 600))
    f = DAHL.force(x) + 1e-3 * np.random.default_rng(0).standard_normal(x.size)
    fit = fit_dahl(x, f, seed=1)
    assert "MN/m" in repr(fit) and "mN" in repr(fit)
    h = fit._repr_html_()
    assert "<table" in h and "sigma" in h and "estimate" in h


def test_campaign_and_shootout_display(tmp_path) -> None:
    move = niasa.profiles.point_to_point(1e-3, 1.0)
    pattern = niasa.StepPattern(up=1, back=1, passes=1)
    res = niasa.campaign(
        STAGE, {"PID": PID, "NIASA": NIASA}, move, pattern, record=0.2, in_position_window=0.1
    )
    assert "<table" in res._repr_html_() and "NIASA" in res._repr_html_()
    pytest.importorskip("matplotlib")
    import matplotlib

    matplotlib.use("Agg")
    ax = res.plot(label="run A", ls="--").axes[0]
    assert any(line.get_label() == "run A PID, mean" for line in ax.get_lines())
    with pytest.raises(niasa.ParameterError, match="Parquet"):
        res.save(tmp_path / "x.csv")
    assert not (tmp_path / "x.csv").exists()


def test_report_repr_is_short() -> None:
    from niasa.reproduce.report import Comparison, Report, Section

    rep = Report("t", ["intro"], {"mode": "quick", "seed": 0}, [Section("one")])
    assert len(repr(rep)) < 200 and "1 sections" in repr(rep)
    assert "<table" in rep._repr_html_()
    assert Comparison  # the report's row type is importable alongside


# -- 2. own stage and controllers ---------------------------------------------------------


@pytest.mark.parametrize(
    "obj",
    [
        STAGE,
        niasa.Stage.als130h(),
        STAGE.replace(friction=None, current_bandwidth=2000.0),
        STAGE.replace(friction=niasa.MaxwellSlip.matching(DAHL, 5)),
        STAGE.replace(friction=niasa.LuGre(8.66e6, 2000.0, 0.1, 0.64, 0.8, 1e-3)),
        DAHL,
        *CONTROLLERS,
    ],
    ids=lambda o: type(o).__name__,
)
def test_to_dict_and_toml_round_trip_exactly(obj, tmp_path) -> None:
    cls = type(obj)
    d = obj.to_dict()
    assert d["kind"] == cls.kind
    assert cls.from_dict(d) == obj
    path = obj.save(tmp_path / "obj.toml")
    back = cls.load(path)
    assert back == obj and repr(back) == repr(obj)


def test_round_trip_keeps_awkward_floats(tmp_path) -> None:
    pid = PID.replace(kp=0.1 + 0.2, ki=1e-300 * 1e300 / 3, kd=np.nextafter(894.0, 1e9))
    assert niasa.Pid.load(pid.save(tmp_path / "p.toml")) == pid


def test_from_dict_refuses_wrong_kind_and_unknown_keys(tmp_path) -> None:
    with pytest.raises(niasa.ParameterError, match="not a Stage"):
        niasa.Stage.from_dict(PID.to_dict())
    with pytest.raises(niasa.ParameterError, match="unknown key"):
        niasa.Pid.from_dict({**PID.to_dict(), "kpp": 1.0})
    with pytest.raises(niasa.ParameterError, match="kind"):
        niasa.Pid.from_dict({"kp": 1.0})
    with pytest.raises(niasa.ParameterError, match="TOML"):
        STAGE.save(tmp_path / "stage.json")
    (tmp_path / "bad.toml").write_text("mass = [", "utf-8")
    with pytest.raises(niasa.ParameterError, match=r"bad\.toml"):
        niasa.Stage.load(tmp_path / "bad.toml")


def test_hand_written_stage_file(tmp_path) -> None:
    (tmp_path / "mine.toml").write_text(
        'kind = "Stage"\nmass = 2.5\nsample_rate = 10000.0\nforce_constant = 9.0\n'
        'current_limit = 5.0\n\n[friction]\nkind = "Dahl"\nsigma = 5e6\nfc = 0.3\n',
        "utf-8",
    )
    st = niasa.Stage.load(tmp_path / "mine.toml")
    assert st.mass == 2.5 and st.friction == niasa.Dahl(5e6, 0.3) and st.substeps == 4


def _log(tmp_path, header: str, rows: list[str]):
    path = tmp_path / f"log{len(list(tmp_path.iterdir()))}.csv"
    path.write_text(header + "\n" + "\n".join(rows) + "\n", "utf-8")
    return path


def test_load_log_encoder_counts_and_time_column(tmp_path) -> None:
    from niasa.io import load_log

    rows = [f"{k * 125e-6!r},{10 * k},{0.1 * k}" for k in range(10)]
    path = _log(tmp_path, "time [s],position [counts],current [A]", rows)
    log = load_log(path, time_column="time", resolution=61e-12)
    np.testing.assert_allclose(log.position, 61e-12 * 10 * np.arange(10))
    with pytest.raises(niasa.ParameterError, match="resolution"):
        load_log(path, time_column="time")
    path2 = _log(tmp_path, "t,position,current", [f"{k * 125e-6!r},{k * 1e-9},0" for k in range(5)])
    with pytest.raises(niasa.ParameterError, match="not counts"):
        load_log(path2, resolution=61e-12)
    half = _log(tmp_path, "t,position,current", [f"{k * 125e-6!r},{k + 0.5},0" for k in range(5)])
    with pytest.raises(niasa.io.LogError, match="whole number"):
        load_log(half, position_unit="counts", resolution=61e-12)
    with pytest.raises(niasa.ParameterError, match="time_column"):
        load_log(path2, time="t0", time_column="time")
    # 61 typed for 61 pm: a warning first, then the log's own magnitude check refuses it.
    with pytest.warns(niasa.UnitWarning, match="resolution"):
        with pytest.raises(niasa.io.LogError, match="implausible"):
            load_log(path, time_column="time", resolution=61.0)


# -- 3. unit warnings -----------------------------------------------------------------------


@pytest.mark.parametrize(
    "make",
    [
        lambda: niasa.Dahl(8.66, 0.64),
        lambda: niasa.Niasa(PID, tau_d=0.01, sigma_hat=4, fc_hat=0.6),
        lambda: niasa.Niasa(PID, tau_d=10, sigma_hat=4e6, fc_hat=0.6),
        lambda: STAGE.replace(mass=1800),
        lambda: STAGE.replace(encoder_resolution=61),
        lambda: niasa.ResetPid(PID, band=74e-3 * 1e3),
    ],
)
def test_unit_slips_warn(make) -> None:
    with pytest.warns(niasa.UnitWarning, match="unit slip"):
        make()


def test_settling_time_in_metres_warns(trace: niasa.Trace) -> None:
    with pytest.warns(niasa.UnitWarning, match="tol"):
        trace.settling_time(3)


def test_unit_warnings_can_be_silenced_and_are_never_errors() -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with niasa.unit_warnings(False):
            d = niasa.Dahl(8.66, 0.64)
        assert d.sigma == 8.66
        niasa.set_unit_warnings(False)
        try:
            niasa.Dahl(8.66, 0.64)
        finally:
            niasa.set_unit_warnings(True)
    assert issubclass(niasa.UnitWarning, UserWarning)
    assert not issubclass(niasa.UnitWarning, niasa.NiasaError)


def test_warning_points_at_the_caller(trace: niasa.Trace) -> None:
    for make in (
        lambda: niasa.Dahl(8.66, 0.64),
        lambda: STAGE.replace(mass=1800.0),
        lambda: NIASA.replace(tau_d=10.0),
        lambda: trace.settled(3.0),
        lambda: niasa.Stage.from_dict({**STAGE.to_dict(), "mass": 1800.0}),
    ):
        with pytest.warns(niasa.UnitWarning) as rec:
            make()
        assert rec[0].filename == __file__


def test_plausible_values_do_not_warn() -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        niasa.Stage.als130h()
        niasa.Dahl(0.0, 0.64)  # zero stiffness: a feature, not a slip
        for c in CONTROLLERS:
            c.replace()


# -- 4. interop ----------------------------------------------------------------------------


def test_loop_transmission_works_with_python_control() -> None:
    control = pytest.importorskip("control")
    pytest.importorskip("matplotlib")
    import matplotlib

    matplotlib.use("Agg")
    lin = niasa.linear_loop(STAGE, PID, np.geomspace(1, 3000, 300))
    sys_ = lin.to_control()
    control.bode_plot(sys_)
    _gm, pm, _wg, _wp = control.margin(sys_)
    assert abs(pm - lin.phase_margin_deg) < 0.5
    assert np.isfinite(lin.gain_margin_db) and lin.gain_margin_db > 0


def test_gain_margin_s_and_t() -> None:
    """Fails if the gain margin is off by more than 0.2 dB: the loop with every gain scaled by
    the margin must be marginally stable (closed-loop poles on the unit circle, ``|S|`` peaking
    beyond 30 dB), 2.5 % less gain stable, 2.5 % more unstable."""
    lin = niasa.linear_loop(STAGE, PID, np.geomspace(1, 3900, 400))
    s, t = lin.sensitivity(), lin.complementary()
    np.testing.assert_allclose(s.L + t.L, 1.0, atol=1e-12)
    # The gain margin: |L| at the -180° crossing above the crossover.
    above = lin.freqs > lin.crossover_hz
    ph = np.rad2deg(np.angle(lin.L[above]))
    k = int(np.argmin(np.abs(np.abs(ph) - 180.0)))
    assert lin.gain_margin_db == pytest.approx(-lin.magnitude_db[above][k], abs=0.3)
    assert np.max(s.magnitude_db) < 20  # the loop as tuned is well damped
    # ... and a loop scaled by that margin (L is linear in the gains) is marginally stable.
    gain = 10 ** (lin.gain_margin_db / 20)

    def scaled(factor: float) -> niasa.Pid:
        g = gain * factor
        return PID.replace(kp=g * PID.kp, ki=g * PID.ki, kd=g * PID.kd)

    def radius(factor: float) -> float:
        return float(np.max(np.abs(niasa.frequency.closed_loop_poles(STAGE, scaled(factor)))))

    assert radius(0.975) < 1.0 < radius(1.025)
    assert radius(1.0) == pytest.approx(1.0, abs=2e-3)
    marginal = niasa.linear_loop(STAGE, scaled(1.0), np.geomspace(1, 3900, 4000))
    assert np.max(marginal.sensitivity().magnitude_db) > 30


def test_pid_to_control_matches_the_discrete_law() -> None:
    control = pytest.importorskip("control")
    for pid in (PID, PID.replace(derivative_cutoff=None)):
        c = pid.to_control(STAGE)
        assert c.dt == STAGE.period
        f = np.array([1.0, 50.0, 700.0])
        z = np.exp(2j * np.pi * f * STAGE.period)
        a = 0.0 if pid.derivative_cutoff is None else np.exp(-2 * np.pi * 500.0 * STAGE.period)
        ref = (
            pid.kp
            + pid.ki * STAGE.period * z / (z - 1)
            + pid.kd * (1 - a) / STAGE.period * (z - 1) / (z - a)
        )
        np.testing.assert_allclose(c(z), ref, rtol=1e-9)
        assert isinstance(c, control.TransferFunction)
    with pytest.raises(niasa.ParameterError, match="stage"):
        PID.to_control("stage")


def test_trace_to_pandas_plain_columns(trace: niasa.Trace) -> None:
    df = trace.to_pandas()
    assert "position" in df.columns and df.index.name == "t"
    assert df.attrs["units"]["position"] == "m" and df.attrs["units"]["t"] == "s"
    np.testing.assert_array_equal(df["error"].to_numpy(), trace.error)


def test_plot_label_and_kwargs(trace: niasa.Trace) -> None:
    pytest.importorskip("matplotlib")
    import matplotlib

    matplotlib.use("Agg")
    ax = trace.plot(label="NIASA", color="C2").axes[0]
    assert ax.get_lines()[0].get_label() == "NIASA"
    lin = niasa.linear_loop(STAGE, PID, np.geomspace(1, 3000, 50))
    fig = lin.plot(label="L")
    assert lin.sensitivity().plot(ax=fig, label="S", ls="--") is fig
    assert len(fig.axes[0].get_lines()) >= 2


@pytest.mark.parametrize(
    ("module", "extra"),
    [
        ("matplotlib.pyplot", "plot"),
        ("control", "control"),
        ("pyarrow", "parquet"),
        ("distributed", "dask"),
    ],
)
def test_install_hints(monkeypatch, module: str, extra: str) -> None:
    from niasa._extras import require

    monkeypatch.setitem(sys.modules, module, None)
    with pytest.raises(ImportError, match=rf"pip install 'niasa\[{extra}\]'"):
        require(module)


def test_to_control_install_hint(monkeypatch) -> None:
    monkeypatch.setitem(sys.modules, "control", None)
    lin = niasa.linear_loop(STAGE, PID, np.geomspace(1, 3000, 20))
    with pytest.raises(ImportError, match=r"niasa\[control\]"):
        lin.to_control()
    with pytest.raises(ImportError, match=r"niasa\[control\]"):
        PID.to_control(STAGE)


def test_seeds_accept_seed_sequence_and_generator() -> None:
    from niasa import _checks

    ss = np.random.SeedSequence(42)
    assert _checks.seed(ss) == _checks.seed(np.random.SeedSequence(42))
    assert _checks.seed(np.random.default_rng(3)) == _checks.seed(np.random.default_rng(3))
    g = np.random.default_rng(3)
    assert _checks.seed(g) != _checks.seed(g)  # a generator advances
    stage = niasa.Stage.als130h()
    move = niasa.profiles.point_to_point(1e-4, 0.1)
    a = niasa.simulate(stage, PID, move, 0.05, seed=np.random.SeedSequence(7))
    b = niasa.simulate(stage, PID, move, 0.05, seed=_checks.seed(np.random.SeedSequence(7)))
    np.testing.assert_array_equal(a.measured, b.measured)
    with pytest.raises(niasa.ParameterError, match="SeedSequence"):
        _checks.seed("7")
