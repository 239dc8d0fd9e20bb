"""Monte-Carlo campaigns: pairing, determinism over executors, checkpoints, bad input."""

from __future__ import annotations

import concurrent.futures as cf
import dataclasses

import niasa
import numpy as np
import pandas as pd
import pytest
from niasa.metrics import tolerance_label
from niasa.variation import FixedFriction, FrictionDistribution, FrictionMap

STAGE = niasa.Stage.als130h()
PID = niasa.tunings.factory(STAGE)
CTRLS = {"PID": PID, "PID+NIASA": niasa.tunings.niasa_for(PID)}
MOVE = niasa.profiles.point_to_point(1e-3, 1.0)
SMALL = niasa.StepPattern(up=2, back=2, passes=3)
TOLS = np.array([3, 10, 100]) * 1e-9


def small(**kw):
    args = {"tolerances": TOLS, "seed": 5, "record": 2.0, "progress": False}
    args.update(kw)
    return niasa.campaign(STAGE, CTRLS, MOVE, SMALL, **args)


@pytest.fixture(scope="module")
def reference_run():
    return small(workers=1)


def test_table_shape_and_pairing(reference_run):
    steps = reference_run.steps
    assert len(steps) == 2 * SMALL.steps
    a = steps[steps.controller == "PID"].reset_index(drop=True)
    b = steps[steps.controller == "PID+NIASA"].reset_index(drop=True)
    # Same friction draws and geometry for both controllers.
    for col in ("pass", "step", "start", "target", "sigma", "fc"):
        pd.testing.assert_series_equal(a[col], b[col])
    # Pattern geometry: 2 up, 2 back from the origin, passes returning to it.
    np.testing.assert_allclose(a.target[:4], [1e-3, 2e-3, 1e-3, 0.0])
    # Draws vary from step to step within the paper's bounds.
    assert a.sigma.nunique() == len(a)
    assert a.sigma.between(3.46e6, 15.47e6).all() and a.fc.between(0.39, 2.13).all()


def test_noise_is_paired_too():
    same = niasa.campaign(
        STAGE,
        {"A": PID, "B": PID},
        MOVE,
        niasa.StepPattern(1, 1, 2),
        tolerances=TOLS,
        record=0.6,
        progress=False,
    )
    cols = [c for c in same.steps.columns if c != "controller"]
    a = same.steps[same.steps.controller == "A"][cols].reset_index(drop=True)
    b = same.steps[same.steps.controller == "B"][cols].reset_index(drop=True)
    pd.testing.assert_frame_equal(a, b, check_exact=True)


def test_same_result_for_any_number_of_workers(reference_run):
    for workers in (2, 4):
        other = small(workers=workers)
        pd.testing.assert_frame_equal(reference_run.steps, other.steps, check_exact=True)
    with cf.ThreadPoolExecutor(3) as pool:
        other = small(executor=pool)
    pd.testing.assert_frame_equal(reference_run.steps, other.steps, check_exact=True)


def test_same_result_on_a_local_dask_cluster(reference_run):
    distributed = pytest.importorskip("dask.distributed")
    with (
        distributed.LocalCluster(
            n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
        ) as cluster,
        distributed.Client(cluster) as client,
    ):
        other = small(executor=client)
    pd.testing.assert_frame_equal(reference_run.steps, other.steps, check_exact=True)


def test_checkpoint_resume_equals_uninterrupted(reference_run, tmp_path):
    path = tmp_path / "ck.jsonl"
    full = small(checkpoint=path)
    pd.testing.assert_frame_equal(reference_run.steps, full.steps, check_exact=True)
    lines = path.read_text().splitlines(keepends=True)
    assert len(lines) == 1 + 2 * SMALL.passes
    # Interrupted after two chains, with a third cut off mid-write.
    path.write_text("".join(lines[:3]) + lines[3][: len(lines[3]) // 2])
    resumed = small(checkpoint=path)
    pd.testing.assert_frame_equal(reference_run.steps, resumed.steps, check_exact=True)
    assert len(path.read_text().splitlines()) == 1 + 2 * SMALL.passes
    # A checkpoint alone reproduces the result without simulating.
    again = small(checkpoint=path, executor=_RefusingExecutor())
    pd.testing.assert_frame_equal(reference_run.steps, again.steps, check_exact=True)


class _RefusingExecutor(cf.Executor):
    def submit(self, fn, /, *args, **kwargs):
        raise AssertionError("nothing should be left to run")


def test_checkpoint_mismatch_and_corruption_are_refused(tmp_path):
    path = tmp_path / "ck.jsonl"
    small(checkpoint=path)
    with pytest.raises(niasa.CheckpointError, match="different settings"):
        small(checkpoint=path, seed=6)
    lines = path.read_text().splitlines(keepends=True)
    lines[2] = lines[2].replace("0.", "1.", 1)
    path.write_text("".join(lines))
    with pytest.raises(niasa.CheckpointError, match="line 3 is corrupt"):
        small(checkpoint=path)
    path.write_text("not a checkpoint\n")
    with pytest.raises(niasa.CheckpointError, match="header"):
        small(checkpoint=path)


def test_niasa_settles_faster_at_every_tolerance(reference_run):
    s = reference_run.summary()
    for tol in TOLS:
        assert (
            s.loc[("PID+NIASA", tolerance_label(tol)), "mean"]
            < s.loc[("PID", tolerance_label(tol)), "mean"]
        )
    red = reference_run.reduction("PID", "PID+NIASA", resamples=500)
    assert list(red.index) == [tolerance_label(t) for t in TOLS]
    assert list(red.attrs["tolerances"].values()) == list(TOLS)
    assert (red.reduction > 0).all()
    assert ((red.ci_low <= red.reduction) & (red.reduction <= red.ci_high)).all()


def test_summary_counts_unsettled_steps_and_says_so():
    r = small(record=0.5, in_position_window=0.5, tolerances=[0.2e-9, 100e-9])
    s = r.summary()
    assert (s.xs("0.2nm", level="tolerance").unsettled > 0).all()
    assert s.xs("0.2nm", level="tolerance").lower_bound.all()
    assert "lower bound" in s.attrs["note"]
    assert (s.settled + s.unsettled == s.n).all()
    assert not r.steps["settled_0.2nm"].all()
    assert np.isnan(
        r.settling("PID")[~r.steps[r.steps.controller == "PID"]["settled_0.2nm"], 0]
    ).all()


def test_save_load_round_trip_is_exact(reference_run, tmp_path):
    path = tmp_path / "r.parquet"
    reference_run.save(path)
    back = niasa.CampaignResult.load(path)
    pd.testing.assert_frame_equal(reference_run.steps, back.steps, check_exact=True)
    np.testing.assert_array_equal(back.tolerances, reference_run.tolerances)
    assert back.controllers == reference_run.controllers
    assert back.settings == reference_run.settings


def test_friction_specs():
    fixed = small(friction=FixedFriction())
    assert (fixed.steps.sigma == STAGE.friction.sigma).all()
    mapped = small(friction=FrictionMap(positions=(0.0, 2e-3), sigma=(4e6, 12e6), fc=(0.5, 0.9)))
    row = mapped.steps.iloc[0]
    assert row.sigma == pytest.approx(4e6 + 8e6 * row.target / 2e-3)
    tight = niasa.variation.DahlDistribution(
        sigma=niasa.variation.TruncatedNormal(5e6, 0.0, 5e6, 5e6),
        fc=niasa.variation.TruncatedNormal(0.5, 0.01, 0.45, 0.55),
    )
    drawn = small(friction=tight)
    assert (drawn.steps.sigma == 5e6).all() and drawn.steps.fc.between(0.45, 0.55).all()
    relative = FrictionDistribution(
        stiffness=niasa.variation.TruncatedNormal(0.5, 0.0, 0.5, 0.5),
        force=niasa.variation.TruncatedNormal(1.0, 0.01, 0.9, 1.1),
    )
    scaled = small(friction=relative)
    assert (scaled.steps.sigma == 0.5 * STAGE.friction.sigma).all()
    assert scaled.steps.fc.between(0.9 * STAGE.friction.fc, 1.1 * STAGE.friction.fc).all()


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"tolerances": []}, "tolerances"),
        ({"tolerances": [3e-9, -1e-9]}, "tolerances"),
        ({"record": 0.3}, "record"),
        ({"record": -1.0}, "record"),
        ({"workers": 0}, "workers"),
        ({"executor": "threads"}, "executor"),
        ({"seed": -1}, "seed"),
    ],
)
def test_bad_arguments_are_named(kwargs, name):
    with pytest.raises(niasa.ParameterError) as e:
        small(**kwargs)
    assert e.value.parameter == name


def test_bad_pattern_move_and_controllers():
    off = niasa.StepPattern(up=30, back=0, passes=1)
    with pytest.raises(niasa.ParameterError, match="travel") as e:
        niasa.campaign(STAGE, CTRLS, niasa.profiles.point_to_point(5e-3, 1.0), off)
    assert e.value.parameter == "pattern"
    with pytest.raises(niasa.ParameterError) as e:
        niasa.campaign(STAGE, {"x": "pid"}, MOVE, SMALL)
    assert e.value.parameter == "controllers"
    with pytest.raises(niasa.ParameterError) as e:
        niasa.campaign(STAGE, {}, MOVE, SMALL)
    assert e.value.parameter == "controllers"
    with pytest.raises(niasa.ParameterError) as e:
        niasa.campaign(STAGE, CTRLS, 5e-3, SMALL)
    assert e.value.parameter == "move"
    with pytest.raises(niasa.ParameterError) as e:
        niasa.StepPattern(up=0, back=0)
    assert e.value.parameter == "pattern"
    with pytest.raises(niasa.ParameterError) as e:
        niasa.StepPattern(passes=2.5)
    assert e.value.parameter == "passes"
    with pytest.raises(niasa.ParameterError):
        small().reduction("PID", "nope")


def test_default_distribution_has_the_papers_moments():
    """On the default stage the relative default is Table 2 itself."""
    d = FrictionDistribution()
    sigma, fc = d.draw(np.random.default_rng(0), np.zeros(100_000), STAGE.friction)
    assert sigma.mean() == pytest.approx(8.66e6, rel=0.005)
    assert sigma.std() == pytest.approx(1.84e6, rel=0.01)
    assert fc.mean() == pytest.approx(0.64, rel=0.005)
    assert fc.std() == pytest.approx(0.18, rel=0.01)
    assert sigma.min() >= 3.46e6 and sigma.max() <= 15.47e6
    assert fc.min() >= 0.39 and fc.max() <= 2.13
    with pytest.raises(niasa.ParameterError):
        niasa.variation.TruncatedNormal(0.5, 0.5, 0.4, 0.6)


def test_batches_fill_their_lanes_across_controllers_of_one_kind():
    """Fails if a campaign's executor tasks split chains of one controller kind into partly
    empty batches (a map's points of ten passes each as 8 + 2 chains, the two run without lane
    groups) or mix two kinds in one batch (niasa-core would split its lanes), or lose a chain.
    """
    from niasa.campaigns.run import _BATCH, _batches, _ChainTask

    pid = niasa.tunings.factory(niasa.Stage.als130h())
    controllers = {f"p{i}": niasa.tunings.niasa_for(pid) for i in range(3)} | {"PID": pid}
    fields = [f.name for f in dataclasses.fields(_ChainTask)][4:]
    todo = [
        _ChainTask(name, k, None, c, **dict.fromkeys(fields))  # type: ignore[arg-type]
        for name, c in controllers.items()
        for k in range(10)
    ]
    batches = _batches(todo)
    assert sorted((t.name, t.pass_index) for b in batches for t in b) == sorted(
        (t.name, t.pass_index) for t in todo
    )
    assert all(len({type(t.controller).kind for t in b}) == 1 for b in batches)
    assert _BATCH == 8
    assert [len(b) for b in batches] == [8, 8, 8, 6, 8, 2]
