"""`niasa.shootout`: every compensator on every plant, paired, with the campaign machinery."""

from __future__ import annotations

import dataclasses

import niasa
import numpy as np
import pytest
from niasa.campaigns.shootout import SHAPING_PERIODS, shaped_reference
from niasa.frequency import crossover_hz

STAGE = niasa.Stage.als130h()
PID = niasa.tunings.factory(STAGE)
PLANTS = {
    "Dahl": STAGE.friction,
    "Maxwell-slip": niasa.MaxwellSlip.matching(STAGE.friction, elements=8),
}
KW = {"record": 0.3, "in_position_window": 0.05, "seed": 2, "progress": False}


@pytest.fixture(scope="module")
def result() -> niasa.ShootoutResult:
    comps = {
        "PID": PID,
        "NIASA": niasa.tunings.niasa_for(PID),
        "reset": niasa.ResetPid.default(PID, STAGE.friction),
    }
    return niasa.shootout(
        STAGE,
        comps,
        niasa.profiles.point_to_point(1e-3, 1.0),
        PLANTS,
        niasa.StepPattern(up=2, back=2, passes=2),
        **KW,
    )


def test_paired_on_each_plant_and_tabulated(result: niasa.ShootoutResult) -> None:
    steps = result.steps
    assert list(steps.plant.unique()) == list(PLANTS)
    for _, df in steps.groupby("plant"):
        per = [g[["start", "target"]].to_numpy() for _, g in df.groupby("controller")]
        assert all(np.array_equal(per[0], p) for p in per[1:])  # the same steps
    dahl = steps[steps.plant == "Dahl"]
    sig = [g["sigma"].to_numpy() for _, g in dahl.groupby("controller")]
    assert all(np.array_equal(sig[0], s) for s in sig[1:])  # the same draws
    table = result.table()
    assert table.index.names == ["plant", "compensator", "tolerance"]
    assert {
        "mean",
        "std",
        "median",
        "p95",
        "unsettled",
        "in_position_noise",
        "peak_error",
    } <= set(table.columns)
    red = result.reduction("PID", resamples=200)
    assert set(red.index.get_level_values("compensator")) == {"NIASA", "reset"}
    niasa_dahl = red.loc[("Dahl", "NIASA")]["reduction"]
    assert niasa_dahl.iloc[-1] > 0  # at ±100 nm (the short record leaves ±3 nm unsettled)


def test_save_load_round_trip(result: niasa.ShootoutResult, tmp_path) -> None:
    path = tmp_path / "shootout.parquet"
    result.save(path)
    back = niasa.ShootoutResult.load(path)
    assert back.plants == result.plants and back.compensators == result.compensators
    for plant in result.plants:
        a, b = result.results[plant].steps, back.results[plant].steps
        assert a.equals(b)


def test_checkpoints_per_plant_resume(tmp_path) -> None:
    comps = {"PID": PID, "NIASA": niasa.tunings.niasa_for(PID)}
    move = niasa.profiles.point_to_point(1e-3, 1.0)
    pattern = niasa.StepPattern(up=1, back=1, passes=2)
    cp = tmp_path / "cp.jsonl"
    a = niasa.shootout(STAGE, comps, move, PLANTS, pattern, checkpoint=cp, **KW)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["cp.0.jsonl", "cp.1.jsonl"]
    b = niasa.shootout(STAGE, comps, move, PLANTS, pattern, checkpoint=cp, **KW)
    assert a.steps.equals(b.steps)


def test_plot_has_one_panel_per_plant(result: niasa.ShootoutResult) -> None:
    import matplotlib

    matplotlib.use("Agg", force=True)
    fig = result.plot()
    assert len(fig.axes) == len(PLANTS)
    assert [ax.get_title() for ax in fig.axes] == list(PLANTS)


def test_bad_plants_are_refused() -> None:
    with pytest.raises(niasa.ParameterError, match="plants"):
        niasa.shootout(STAGE, {"PID": PID}, niasa.profiles.point_to_point(1e-3, 1.0), {})
    with pytest.raises(niasa.ParameterError, match="plants"):
        niasa.shootout(STAGE, {"PID": PID}, niasa.profiles.point_to_point(1e-3, 1.0), {"x": "Dahl"})


# -- a compensator with its own move (the shaped-reference baseline) ----------------------------

MOVE = niasa.profiles.point_to_point(1e-3, 1.0)
PATTERN = niasa.StepPattern(up=2, back=2, passes=2)
DAHL = {"Dahl": STAGE.friction}
TIMES = [
    f"{kind}_{niasa.metrics.tolerance_label(t)}"
    for kind in ("settling", "entry")
    for t in niasa.campaigns.DEFAULT_TOLERANCES
]


def _rows(res: niasa.CampaignResult, name: str):
    return res.steps.iloc[res.rows_of(name)].reset_index(drop=True)


@pytest.fixture(scope="module")
def shaped() -> tuple[niasa.ShootoutResult, niasa.Pid, niasa.profiles.PointToPoint]:
    law, move = shaped_reference(STAGE, PID, MOVE)
    res = niasa.shootout(
        STAGE,
        {"PID": PID, "shaped": law},
        MOVE,
        {**DAHL, "Maxwell-slip": PLANTS["Maxwell-slip"]},
        PATTERN,
        moves={"shaped": move},
        **KW,
    )
    return res, law, move


def test_shaped_times_count_from_the_end_of_the_unshaped_move_once(shaped) -> None:
    """Fails if the time offset is applied zero times or twice, if the shaped row's record does
    not end at the same instant as the others' (record − Δ after its own, later, end), or if
    adding it changes the other rows: its settling and entry times are exactly those of a plain
    campaign of the shaped move with record − Δ, plus Δ = the durations' difference, and the
    PID's rows are those of a shoot-out without it, bit for bit."""
    res, law, move = shaped
    delta = move.duration - MOVE.duration
    assert delta > 1e-3 and res.offsets == {"PID": 0.0, "shaped": delta}
    got = res.results["Dahl"]
    assert got.record == KW["record"]
    alone = niasa.campaign(
        STAGE,
        {"shaped": law},
        move,
        PATTERN,
        record=KW["record"] - delta,
        in_position_window=KW["in_position_window"],
        seed=KW["seed"],
        progress=False,
    )
    want = _rows(alone, "shaped")[TIMES].to_numpy() + delta
    np.testing.assert_array_equal(_rows(got, "shaped")[TIMES].to_numpy(), want)
    assert np.isfinite(want).any()
    plain = niasa.shootout(STAGE, {"PID": PID}, MOVE, DAHL, PATTERN, **KW)
    assert _rows(got, "PID").equals(_rows(plain.results["Dahl"], "PID"))


def test_shaped_row_runs_on_the_same_steps_and_draws(shaped) -> None:
    """Fails if the shaped row's campaign makes other steps or draws its own friction (another
    seed or stream): per plant its start, target and drawn parameters equal the PID's."""
    res, _, _ = shaped
    for plant, cols in (
        ("Dahl", ["sigma", "fc"]),
        ("Maxwell-slip", ["stiffness_scale", "force_scale"]),
    ):
        r = res.results[plant]
        a, b = _rows(r, "PID"), _rows(r, "shaped")
        keys = ["pass", "step", "start", "target", *cols]
        assert a[keys].equals(b[keys]), plant
        assert a[cols[0]].nunique() > 1  # drawn per step, not one value


def test_own_move_of_the_same_motion_gives_the_pid_row_bit_for_bit() -> None:
    """Fails if a compensator with a move of its own is not paired with the others (its
    campaign draws other friction, other noise or other steps) or gets a time shift it should
    not: a velocity limit that never binds is another move but the same motion, so it runs in a
    campaign of its own with offset 0 and must give the PID's row bit for bit."""
    same = niasa.profiles.point_to_point(1e-3, 1.0, vmax=1.0)
    assert same != MOVE and same.duration == MOVE.duration
    res = niasa.shootout(
        STAGE, {"PID": PID, "own": PID}, MOVE, DAHL, PATTERN, moves={"own": same}, **KW
    )
    assert res.offsets == {"PID": 0.0, "own": 0.0}
    r = res.results["Dahl"]
    assert set(r.settings["moves"]) == {"PID", "own"}  # two campaigns ran
    a, b = _rows(r, "PID"), _rows(r, "own")
    assert a.drop(columns="controller").equals(b.drop(columns="controller"))


def test_vanishing_shaping_window_gives_the_unshaped_row_up_to_the_offset() -> None:
    """Fails if the shaped row's time offset is not its snap window or its physics are not the
    unshaped move's in the limit: with a snap limit so high that the window is one sample T,
    the offset is T and every ±100 nm settling time is the jerk-limited PID's plus T, to within
    the one sample the window moves the move's end."""
    jerk = 50.0
    base = niasa.profiles.point_to_point(1e-3, 1.0, jerk=jerk)
    move = niasa.profiles.point_to_point(1e-3, 1.0, jerk=jerk, snap=2 * jerk / STAGE.period)
    res = niasa.shootout(
        STAGE, {"PID": PID, "shaped": PID}, base, DAHL, PATTERN, moves={"shaped": move}, **KW
    )
    assert res.offsets["shaped"] == pytest.approx(STAGE.period, rel=1e-9)
    r = res.results["Dahl"]
    a, b = r.settling("PID")[:, -1], r.settling("shaped")[:, -1]
    assert np.isfinite(a).all() and np.isfinite(b).all()
    assert np.abs(b - STAGE.period - a).max() <= STAGE.period * (1 + 1e-9)


def test_unsettled_shaped_steps_are_censored_at_the_common_record(shaped) -> None:
    """Fails if an unsettled shaped step is dropped, shifted, or censored at its own record
    (record − Δ) or at record + Δ: the short record leaves some unsettled at a tolerance where
    others settle, and the restricted mean counts each at the common record, every settled time
    inside it."""
    res, _, _ = shaped
    r = res.results["Dahl"]
    every = r.settling("shaped")
    mixed = [j for j in range(every.shape[1]) if 0 < np.isnan(every[:, j]).sum() < len(every)]
    assert mixed
    j = mixed[0]
    t, label = every[:, j], niasa.metrics.tolerance_label(r.tolerances[j])
    assert np.nanmax(every) <= KW["record"] + 1e-12
    row = r.summary().loc[("shaped", label)]
    assert row["unsettled"] == np.isnan(t).sum() and bool(row["lower_bound"])
    assert row["mean"] == pytest.approx(np.mean(np.where(np.isnan(t), KW["record"], t)), rel=1e-12)
    red = r.reduction("PID", "shaped", resamples=50).loc[label]
    assert red["not_settled_other"] == np.isnan(t).sum()


def test_shaped_reference_follows_its_stated_rule() -> None:
    """Fails if the baseline's jerk, snap window or snap feedforward drift from the rule stated
    in ``SHAPING_PERIODS``: jerk a·f_c, window 1/f_c, ksff = −kaff T²/12 (0 without kaff)."""
    hp = niasa.tunings.high_performance(STAGE)
    move = niasa.profiles.point_to_point(5e-3, 10.0)
    law, shaped_move = shaped_reference(STAGE, hp, move)
    fc = crossover_hz(STAGE, hp)
    assert SHAPING_PERIODS == 1.0
    assert shaped_move.jerk == pytest.approx(10.0 * fc, rel=1e-12)
    jerk_only = niasa.profiles.point_to_point(5e-3, 10.0, jerk=shaped_move.jerk)
    assert shaped_move.duration - jerk_only.duration == pytest.approx(1.0 / fc, rel=1e-9)
    assert shaped_move.peak_accel <= 10.0 * (1 + 1e-12) and shaped_move.distance == 5e-3
    assert law.ksff == pytest.approx(-hp.kaff * STAGE.period**2 / 12, rel=1e-12) and law.ksff < 0
    assert dataclasses.replace(law, ksff=0.0) == hp
    assert shaped_reference(STAGE, PID, move)[0] == PID  # the factory PID has no kaff


def test_campaign_runs_the_snap_limited_move() -> None:
    """Fails if the chain runner drops a move's snap limit (it once ran the jerk-limited move
    silently): one campaign step of a shaped move equals one simulation of it, and differs from
    the jerk-limited move's."""
    law, move = shaped_reference(STAGE, niasa.tunings.high_performance(STAGE), MOVE)
    quiet = STAGE.without_noise()
    tols = np.array([3e-9, 100e-9])

    def step(m: niasa.profiles.PointToPoint) -> np.ndarray:
        r = niasa.campaign(
            quiet,
            {"law": law},
            m,
            niasa.StepPattern(1, 0, 1),
            niasa.variation.FixedFriction(),
            tols,
            record=0.3,
            in_position_window=0.05,
            warmup=False,
            progress=False,
        )
        return np.concatenate([r.settling("law")[0], r.steps["peak_error"].to_numpy()])

    tr = niasa.simulate(quiet, law, move, move.duration + 0.3, noise=False)
    np.testing.assert_array_equal(step(move), [*tr.settling_time(tols), tr.peak_error()])
    jerk_only = niasa.profiles.point_to_point(MOVE.distance, MOVE.accel, jerk=move.jerk)
    assert not np.array_equal(step(move), step(jerk_only))


def test_bad_moves_are_refused() -> None:
    """Fails if a move that makes other steps, ends before the shoot-out's move, belongs to no
    compensator, or leaves no room for the in-position window is accepted."""
    law, move = shaped_reference(STAGE, PID, MOVE)
    comps = {"PID": PID, "shaped": law}
    farther = niasa.profiles.point_to_point(2e-3, 1.0)
    bad = [
        ({"shaped": farther}, "moves", KW),
        ({"shaped": niasa.profiles.point_to_point(1e-3, 1.0, start=1e-3)}, "moves", KW),
        ({"nobody": move}, "moves", KW),
        ({"shaped": "fast"}, "moves", KW),
        ({"shaped": move}, "record", {**KW, "record": 0.05, "in_position_window": 0.05}),
    ]
    for moves, name, kw in bad:
        with pytest.raises(niasa.ParameterError, match=name):
            niasa.shootout(STAGE, comps, MOVE, DAHL, PATTERN, moves=moves, **kw)
    with pytest.raises(niasa.ParameterError, match="shorter"):
        niasa.shootout(STAGE, comps, move, DAHL, PATTERN, moves={"shaped": MOVE}, **KW)


def test_offsets_survive_save_and_load(shaped, tmp_path) -> None:
    """Fails if a saved shoot-out forgets its time offsets or common record (a reloaded shaped
    row would read as measured from its own move's end, censored at its own record)."""
    res, _, _ = shaped
    path = tmp_path / "shaped.parquet"
    res.save(path)
    back = niasa.ShootoutResult.load(path)
    assert back.offsets == res.offsets and back.offsets["shaped"] > 0
    assert back.results["Dahl"].record == KW["record"]
    assert back.table().equals(res.table())
