"""niasa.sweep, its outcome classes and the limit-cycle detector (tiny campaigns)."""

from __future__ import annotations

import dataclasses

import niasa
import numpy as np
import pytest
from niasa.campaigns.outcome import detect_limit_cycle
from niasa.campaigns.sweep import grid_points

T = 1.0 / 8000.0
TOL = 3e-9


def _noise(n: int, seed: int = 0) -> np.ndarray:
    return 0.4e-9 * np.random.default_rng(seed).standard_normal(n)


def test_detector_finds_a_constructed_hunting_loop() -> None:
    """Fails if a sustained 37 Hz, 12 nm oscillation in noise is not read as a limit cycle
    with its period (the detector's periodicity or amplitude test broken)."""
    t = np.arange(8000) * T
    hunting = 12e-9 * np.sign(np.sin(2 * np.pi * 37.0 * t)) * np.abs(np.sin(2 * np.pi * 37 * t))
    reading = detect_limit_cycle(hunting + _noise(t.size), T, TOL)
    assert reading.kind == "limit_cycle"
    assert reading.period == pytest.approx(1 / 37.0, rel=0.03)
    assert reading.amplitude == pytest.approx(12e-9, rel=0.2)


def test_detector_calls_a_slow_creep_slow() -> None:
    """Fails if a monotone creep still outside the band at the end of the record (a loop that
    settles, slowly) is called a limit cycle or divergence."""
    t = np.arange(8000) * T
    creep = 60e-9 * np.exp(-t / 0.5)
    reading = detect_limit_cycle(creep + _noise(t.size), T, TOL)
    assert reading.kind == "slow"


def test_detector_calls_a_decaying_oscillation_slow() -> None:
    """Fails if a lightly damped ring that is still decaying (it settles later) is called a
    sustained limit cycle: the decay test is what separates them."""
    t = np.arange(8000) * T
    ring = 80e-9 * np.exp(-t / 0.15) * np.cos(2 * np.pi * 40 * t)
    assert detect_limit_cycle(ring + _noise(t.size), T, TOL).kind == "slow"


def test_detector_growth_and_band() -> None:
    """Fails if a growing oscillation is not 'diverged', or noise inside the band is not
    'settled'."""
    t = np.arange(8000) * T
    growing = 5e-9 * np.exp(t / 0.2) * np.sin(2 * np.pi * 30 * t)
    assert detect_limit_cycle(growing, T, TOL).kind == "diverged"
    assert detect_limit_cycle(_noise(t.size), T, TOL).kind == "settled"
    with pytest.raises(niasa.ParameterError, match="tolerance"):
        detect_limit_cycle(_noise(100), T, -1.0)


def test_grid_points_product_and_list() -> None:
    """Fails if the product order (first name slowest) or the list form changes."""
    pts = grid_points({"a": [1, 2], "b": [10, 20, 30]})
    assert len(pts) == 6 and pts[0] == {"a": 1, "b": 10} and pts[1] == {"a": 1, "b": 20}
    assert grid_points([{"a": 1}, {"a": 3}]) == [{"a": 1}, {"a": 3}]
    with pytest.raises(niasa.ParameterError, match="grid"):
        grid_points([{"a": 1}, {"b": 2}])


@pytest.fixture(scope="module")
def tiny() -> tuple:
    stage = niasa.Stage.als130h()
    pid = niasa.tunings.factory(stage)
    move = niasa.profiles.point_to_point(1e-4, 1.0)
    return stage, pid, move


def _build(stage, pid):
    def build(sigma_ratio: float, tau_d: float):
        return stage, niasa.Niasa.for_stage(pid, stage, sigma_ratio, tau_d=tau_d)

    return build


def _small(tiny, **run) -> niasa.SweepResult:
    """The small 3 × 2 map (a repeated point) of these tests, run with ``run``'s options."""
    stage, pid, move = tiny
    return niasa.sweep(
        _build(stage, pid),
        {"sigma_ratio": [0.46, 0.46, 1.0], "tau_d": [0.01, 0.02]},
        move,
        niasa.StepPattern(1, 1, 2),
        tolerances=[3e-9, 10e-9],
        record=0.3,
        progress=False,
        **run,
    )


@pytest.fixture(scope="module")
def small_sweep(tiny) -> niasa.SweepResult:
    return _small(tiny, workers=1)


def test_sweep_table_is_paired(small_sweep) -> None:
    """Fails if two equal points of a map see different draws or noise (the map must be paired
    across its points), or a column of the table is missing."""
    t = small_sweep.table
    assert len(t) == 6
    for col in ("sigma_ratio", "tau_d", "mean_3nm", "p95_10nm", "unsettled_3nm", "outcome"):
        assert col in t.columns
    same = t[(t["sigma_ratio"] == 0.46)]
    a, b = same[same["tau_d"] == 0.01], same[same["tau_d"] == 0.01]
    assert a["mean_3nm"].iloc[0] == b["mean_3nm"].iloc[1]
    assert set(t["outcome"]) <= {"settled", "slow", "limit_cycle", "diverged"}
    assert (t["mean_3nm"] > 0).all() and (t["mean_3nm"] <= 0.3).all()


def test_sweep_equals_its_campaign(small_sweep, tiny) -> None:
    """Fails if a point's statistics differ from the campaign of that point alone (the
    grouping of points into one campaign must not change a number)."""
    stage, pid, move = tiny
    ctrl = niasa.Niasa.for_stage(pid, stage, 1.0, tau_d=0.02)
    res = niasa.campaign(
        stage,
        {"x": ctrl},
        move,
        niasa.StepPattern(1, 1, 2),
        tolerances=[3e-9, 10e-9],
        record=0.3,
        in_position_window=0.3,
        workers=1,
        progress=False,
    )
    row = small_sweep.table.iloc[-1]
    assert row["mean_10nm"] == res.summary().loc[("x", "10nm"), "mean"]


def test_sweep_save_load_and_corruption(small_sweep, tmp_path) -> None:
    """Fails if a saved map does not round-trip bit for bit, or a damaged file is read."""
    path = tmp_path / "map.parquet"
    small_sweep.save(path)
    back = niasa.SweepResult.load(path)
    assert back.table.equals(small_sweep.table)
    assert back.settings == small_sweep.settings
    import pyarrow.parquet as pq

    table = pq.read_table(path)
    frame = table.to_pandas()
    frame.loc[0, "mean_3nm"] = 1.0
    import pyarrow as pa

    bad = pa.Table.from_pandas(frame, preserve_index=False).replace_schema_metadata(
        table.schema.metadata
    )
    pq.write_table(bad, tmp_path / "bad.parquet")
    with pytest.raises(niasa.ResultFileError, match="corrupt"):
        niasa.SweepResult.load(tmp_path / "bad.parquet")


def test_sweep_plot_marks_the_boundary(small_sweep) -> None:
    """Fails if the map cannot be drawn, or a coordinate that varies is silently averaged."""
    pytest.importorskip("matplotlib")
    import matplotlib

    matplotlib.use("Agg")
    sub = niasa.SweepResult(
        small_sweep.table.drop_duplicates(["sigma_ratio", "tau_d"]), small_sweep.settings
    )
    fig = sub.plot("sigma_ratio", "tau_d", "mean_3nm")
    assert fig.axes
    with pytest.raises(niasa.ParameterError, match="unknown coordinate"):
        sub.plot("sigma", "tau_d")


def test_detector_on_a_simulated_hunting_loop_and_a_slow_settling_one(tiny) -> None:
    """Fails if NIASA at σ̂ = σ with τ_d = 2 ms (a loop that hunts at about 360 Hz, 20 nm, for
    the whole record) is not a limit cycle, or NIASA at the paper's σ̂ with τ_d = 50 ms cut off
    at 0.3 s (still creeping in, it settles at about 0.47 s) is not 'slow'."""
    stage, pid, _ = tiny
    move = niasa.profiles.point_to_point(5e-3, 1.0)
    hunting = niasa.Niasa.for_stage(pid, stage, 1.0, tau_d=2e-3)
    tr = niasa.simulate(stage, hunting, move, move.duration + 1.0, seed=1)
    reading = detect_limit_cycle(tr.after_move_error(), stage.period, TOL)
    assert reading.kind == "limit_cycle"
    assert 1 / reading.period == pytest.approx(364.0, rel=0.1)
    slow = niasa.Niasa.for_stage(pid, stage, 0.46, tau_d=0.05)
    short = niasa.simulate(stage, slow, move, move.duration + 0.3, seed=1)
    assert detect_limit_cycle(short.after_move_error(), stage.period, TOL).kind == "slow"
    long = niasa.simulate(stage, slow, move, move.duration + 1.0, seed=1)
    assert np.isfinite(long.settling_time(TOL))


def test_sweep_resumes_from_its_checkpoint(small_sweep, tiny, tmp_path) -> None:
    """Fails if a map rerun on its checkpoint file differs from the map it resumes (the
    checkpoint must hold the map's chains under the map's settings)."""
    stage, pid, move = tiny
    kwargs = dict(
        tolerances=[3e-9, 10e-9], record=0.3, workers=1, progress=False, checkpoint=tmp_path / "c"
    )
    grid = {"sigma_ratio": [0.46, 0.46, 1.0], "tau_d": [0.01, 0.02]}
    pattern = niasa.StepPattern(1, 1, 2)
    first = niasa.sweep(_build(stage, pid), grid, move, pattern, **kwargs)
    assert (tmp_path / "c").stat().st_size > 0
    again = niasa.sweep(_build(stage, pid), grid, move, pattern, **kwargs)
    assert again.table.equals(first.table)
    assert first.table.equals(small_sweep.table)


def test_a_diverging_point_is_a_diverged_row_and_leaves_the_others(tiny) -> None:
    """Fails if a point whose loop diverges (a disturbance observer whose nominal mass is a
    sixth of the stage's, Q at 800 Hz: the position runs past ten travels within the record)
    does not read 'diverged' with every step counted unsettled at the record, or if the
    point-by-point rerun of its group changes the stable point's numbers."""
    stage, pid, move = tiny
    from niasa.campaigns.laws import tunable

    dob = tunable(stage, pid)["DOB"].make(fraction=0.5)

    def build(mass: float):
        return stage, dataclasses.replace(dob, bandwidth_hz=800.0, mass=mass)

    kwargs = dict(tolerances=[3e-9, 10e-9], record=1.0, workers=1, progress=False)
    pattern = niasa.StepPattern(1, 1, 1)
    res = niasa.sweep(build, {"mass": [1.8, 0.3]}, move, pattern, **kwargs)
    bad = res.table.iloc[1]
    assert bad["outcome"] == "diverged"
    assert bad["mean_3nm"] == 1.0 and bad["p95_10nm"] == np.inf
    assert bad["unsettled_3nm"] == pattern.steps
    assert not res.stable()[1] and res.stable()[0]
    alone = niasa.campaign(
        stage, {"x": build(1.8)[1]}, move, pattern, in_position_window=0.5, **kwargs
    )
    assert res.table.iloc[0]["mean_10nm"] == alone.summary().loc[("x", "10nm"), "mean"]


def test_sweep_on_a_dask_client_equals_the_thread_pool(small_sweep, tiny, monkeypatch) -> None:
    """Fails if a map run on a dask.distributed client (the `dask` extra; skipped without it)
    differs from the same map on the default thread pool, or if its chains or outcome
    re-simulations run anywhere but on the client's workers."""
    distributed = pytest.importorskip("dask.distributed")
    import threading

    import niasa.simulation
    from niasa import _core

    where: dict[str, set[str]] = {"chains": set(), "resimulated": set()}

    def spy(key, real):
        def call(*a, **k):
            where[key].add(threading.current_thread().name)
            return real(*a, **k)

        return call

    monkeypatch.setattr(_core, "run_chains", spy("chains", _core.run_chains))
    monkeypatch.setattr(niasa.simulation, "simulate", spy("resimulated", niasa.simulation.simulate))
    with distributed.Client(
        processes=False, n_workers=1, threads_per_worker=2, dashboard_address=None
    ) as client:
        res = _small(tiny, executor=client)
    assert res.table.equals(small_sweep.table)
    assert (small_sweep.table["outcome"] != "settled").any()  # there were re-simulations
    for key, names in where.items():
        assert names and all("Dask" in n for n in names), (key, names)
