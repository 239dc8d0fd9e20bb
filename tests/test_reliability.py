"""Issue 11: hostile input, interrupted work and corrupt files.

Each test pins one case of the issue: no abort, no silent loss, no false precision.
"""

from __future__ import annotations

import _thread
import gc
import os
import subprocess
import sys
import textwrap
import threading
import time

import niasa
import numpy as np
import pytest
from niasa import identify
from niasa._parallel import run_parallel
from niasa.cli import main

STAGE = niasa.Stage.als130h()
PID = niasa.tunings.factory(STAGE)
MOVE = niasa.profiles.point_to_point(1e-3, 1.0)
ONE = niasa.StepPattern(up=1, back=1, passes=1)


def _python(code: str, *, limit_bytes: int | None = None) -> subprocess.CompletedProcess[str]:
    """Runs ``code`` in a fresh interpreter (optionally under an address-space cap)."""
    pre = ""
    if limit_bytes is not None:
        pre = (
            "import resource\n"
            f"resource.setrlimit(resource.RLIMIT_AS, ({limit_bytes}, {limit_bytes}))\n"
        )
    env = dict(os.environ, RUST_BACKTRACE="1")
    return subprocess.run(
        [sys.executable, "-c", pre + textwrap.dedent(code)],
        capture_output=True,
        text=True,
        timeout=120,
        env=env,
    )


# -- 1. bounded resources ---------------------------------------------------------------------


@pytest.mark.parametrize("duration", [1e9, 1e15, 1e300])
def test_huge_duration_is_a_parameter_error_naming_samples_and_memory(duration):
    with pytest.raises(niasa.ParameterError, match=r"duration.*samples.*B\)") as e:
        niasa.simulate(STAGE, PID, [0.0], duration)
    assert e.value.parameter == "duration"
    with pytest.raises(niasa.ParameterError, match="duration"):
        niasa.simulate(STAGE, PID, MOVE, duration)


@pytest.mark.parametrize("record", [1e6, 1e300])
def test_huge_campaign_record_is_a_parameter_error(record):
    with pytest.raises(niasa.ParameterError, match=r"record.*samples") as e:
        niasa.campaign(STAGE, {"PID": PID}, MOVE, ONE, record=record, progress=False)
    assert e.value.parameter == "record"


def test_move_too_long_to_sample_is_a_parameter_error_naming_accel():
    slow = niasa.profiles.point_to_point(1e-3, accel=1e-300)
    with pytest.raises(niasa.ParameterError, match=r"accel.*samples") as e:
        niasa.campaign(STAGE, {"PID": PID}, slow, ONE, record=1.0, progress=False)
    assert e.value.parameter == "accel"


def test_simulation_under_a_memory_cap_raises_memory_error_not_abort():
    r = _python(
        """
        import niasa
        stage = niasa.Stage.als130h()
        try:
            niasa.simulate(stage, niasa.tunings.factory(stage), [0.0], 5000.0)
        except MemoryError as e:
            print("MemoryError", e)
        """,
        limit_bytes=2 << 30,
    )
    assert r.returncode == 0, r.stderr[-2000:]
    assert "MemoryError" in r.stdout


# -- 2.-4. files are never damaged or silently wrong ------------------------------------------


def test_checkpoint_refuses_a_foreign_file_and_leaves_it_untouched(tmp_path):
    res = niasa.campaign(STAGE, {"PID": PID}, MOVE, ONE, record=0.6, progress=False)
    parquet = tmp_path / "exp1.parquet"
    res.save(parquet)
    before = parquet.read_bytes()
    with pytest.raises(niasa.CheckpointError, match="not a niasa campaign checkpoint"):
        niasa.campaign(
            STAGE, {"PID": PID}, MOVE, ONE, record=0.6, progress=False, checkpoint=parquet
        )
    assert parquet.read_bytes() == before
    niasa.CampaignResult.load(parquet)  # still readable


def test_checkpoint_line_from_another_campaign_is_refused(tmp_path):
    def run(seed, path):
        return niasa.campaign(
            STAGE, {"PID": PID}, MOVE, ONE, seed=seed, record=0.6, progress=False, checkpoint=path
        )

    a, b = tmp_path / "a.jsonl", tmp_path / "b.jsonl"
    run(1, a)
    run(2, b)
    # b's header with a's (valid, checksummed) chain line.
    b.write_text(b.read_text().splitlines(keepends=True)[0] + a.read_text().splitlines(True)[1])
    with pytest.raises(niasa.CheckpointError, match="line 2 is corrupt or from another"):
        run(2, b)


def test_checkpoint_partial_last_line_dropped_only_after_verification(tmp_path):
    path = tmp_path / "ck.jsonl"
    full = niasa.campaign(
        STAGE, {"PID": PID}, MOVE, ONE, record=0.6, progress=False, checkpoint=path
    )
    header = path.read_text().splitlines(keepends=True)[0]
    path.write_text(header + '{"key": ["PID", 0], "da')  # a cut-off append
    again = niasa.campaign(
        STAGE, {"PID": PID}, MOVE, ONE, record=0.6, progress=False, checkpoint=path
    )
    assert again.steps.equals(full.steps)


def test_saved_result_byte_flips_never_load_changed_values(tmp_path):
    res = niasa.campaign(STAGE, {"PID": PID}, MOVE, ONE, record=0.6, progress=False)
    path = tmp_path / "r.parquet"
    res.save(path)
    raw = path.read_bytes()
    flips = np.linspace(0, len(raw) - 1, 99).astype(int)
    loaded = refused = 0
    for k in flips:
        bad = bytearray(raw)
        bad[k] ^= 0x55
        path.write_bytes(bytes(bad))
        try:
            got = niasa.CampaignResult.load(path)
        except niasa.ResultFileError:
            refused += 1
            continue
        loaded += 1
        assert got.steps.equals(res.steps), f"byte {k} changed the data silently"
        assert got.settings == res.settings and got.controllers == res.controllers
    assert refused > 50 and loaded + refused == 99


def test_load_directory_needs_exactly_one_result(tmp_path):
    res = niasa.campaign(STAGE, {"PID": PID}, MOVE, ONE, record=0.6, progress=False)
    res.save(tmp_path / "a.parquet")
    (tmp_path / "notes.txt").write_text("not a result")
    assert niasa.CampaignResult.load(tmp_path).steps.equals(res.steps)
    res.save(tmp_path / "b.parquet")
    with pytest.raises(niasa.ResultFileError, match="holding 2 niasa campaign results"):
        niasa.CampaignResult.load(tmp_path)


def test_interrupted_reproduce_leaves_the_old_report(tmp_path, monkeypatch):
    import niasa.reproduce as rp
    from niasa.reproduce.figures import new_figure, save

    out = tmp_path / "report"
    out.mkdir()
    (out / "report.html").write_text("old report")
    rp._write_manifest(out)  # an old report: its files listed in its manifest

    def interrupted(ctx):
        fig, _ = new_figure()
        save(fig, ctx, "new.png", "a new figure")
        raise KeyboardInterrupt

    monkeypatch.setattr(rp, "EXPERIMENTS", [("broken", "an interrupted section", interrupted)])
    with pytest.raises(KeyboardInterrupt):
        rp.reproduce(out, quick=True, progress=False)
    assert sorted(p.name for p in out.iterdir()) == ["manifest.json", "report.html"]
    assert (out / "report.html").read_text() == "old report"
    assert not list(tmp_path.glob(".report.*")), "staging left behind"


def test_reproduce_refuses_a_directory_with_other_files(tmp_path):
    (tmp_path / "thesis.tex").write_text("precious")
    with pytest.raises(niasa.ParameterError, match=r"'thesis\.tex' and has no niasa report"):
        niasa.reproduce.reproduce(tmp_path, quick=True)


# -- 5. honest identification -----------------------------------------------------------------


def _not_identified(fit, *names):
    assert not fit.success and fit.reason
    for name in names or fit.ci:
        lo, hi = fit.ci[name]
        assert np.isinf(lo) and np.isinf(hi), (name, fit.ci[name])
    for lo, hi in fit.ci.values():
        assert hi > lo, "never a zero-width interval"


def test_identification_refuses_all_zero_current():
    run = identify.identification_run(STAGE, PID, frequency=8.0)
    tr = run.trace
    with pytest.raises(niasa.ParameterError, match=r"current.*zero") as e:
        identify.friction_from_motion(tr.t, tr.measured, 0 * tr.current, STAGE)
    assert e.value.parameter == "current"


def test_identification_on_friction_free_stage_is_not_a_success():
    run = identify.identification_run(STAGE.replace(friction=None), PID, frequency=8.0)
    _not_identified(run.fit)
    assert "zero-friction" in run.fit.reason


def test_dither_only_does_not_identify_fc():
    rng = np.random.default_rng(0)
    x = rng.normal(size=4000) * 0.3e-9
    f = niasa.Dahl(8.66e6, 0.64).force(x) + rng.normal(size=4000) * 1e-3
    fit = identify.fit_dahl(x, f)
    _not_identified(fit, "fc")
    assert "fc is not excited" in fit.reason


def test_ten_exact_samples_give_no_zero_width_intervals():
    x = np.sin(np.linspace(0, 6, 10)) * 1e-6
    fit = identify.fit_dahl(x, niasa.Dahl(8.66e6, 0.64).force(x))
    _not_identified(fit)
    assert "10 samples" in fit.reason and "exact" in fit.reason


def test_pure_noise_is_not_a_success():
    rng = np.random.default_rng(0)
    fit = identify.fit_dahl(np.cumsum(rng.normal(size=2000)) * 1e-9, rng.normal(size=2000))
    _not_identified(fit)


def test_path_without_reversal_does_not_separate_fc_from_bias():
    x = np.linspace(0, 2e-6, 2000)
    rng = np.random.default_rng(1)
    f = niasa.Dahl(8.66e6, 0.64).force(x) + 0.05 + rng.normal(size=x.size) * 1e-3
    fit = identify.fit_dahl(x, f)
    _not_identified(fit, "fc", "bias")
    assert "never reverses" in fit.reason


def test_healthy_identification_is_still_a_success():
    fit = identify.identification_run(STAGE, PID, frequency=8.0).fit
    assert fit.success and fit.reason == ""
    assert all(np.isfinite(lo) and np.isfinite(hi) and hi > lo for lo, hi in fit.ci.values())


def test_identification_frequency_above_the_limit_is_refused():
    limit = identify.max_frequency(STAGE.sample_rate)
    with pytest.raises(niasa.ParameterError, match=rf"frequency = 5000.0 Hz.*{limit:.4g} Hz"):
        identify.identification_run(STAGE, PID, frequency=5000.0)
    with pytest.raises(niasa.ParameterError, match="frequency"):
        identify.profile_study(STAGE, PID, frequencies=(8.0, 5000.0), runs=1)


# -- 6. profiles ------------------------------------------------------------------------------


def test_decaying_sine_start_nan_is_refused():
    with pytest.raises(niasa.ParameterError, match="start") as e:
        niasa.profiles.decaying_sine(start=float("nan"))
    assert e.value.parameter == "start"


# -- 7. interruptible -------------------------------------------------------------------------


def test_ctrl_c_during_a_study_cancels_the_queued_work():
    """Ctrl-C (here: raised once the fourth task starts) stops the study: the tasks in flight
    finish, none of the queued ones ever starts. Fails if the queued tasks still run after
    the interrupt (e.g. futures not cancelled: all 200 run in the background).

    The garbage collector is off meanwhile: a collection's callbacks (hypothesis installs one)
    run Python code in the main thread, and an interrupt that lands in one is reported as
    unraisable and lost (seen once in CI: "DID NOT RAISE", then the error at teardown)."""
    started: list[int] = []
    lock = threading.Lock()

    def task(j: int) -> int:
        with lock:
            started.append(j)
            if len(started) == 4:
                _thread.interrupt_main()
        time.sleep(0.02)  # a unit of work; completions also wake the waiting main thread
        return j

    collecting = gc.isenabled()
    gc.disable()
    try:
        with pytest.raises(KeyboardInterrupt):
            run_parallel(task, range(200), workers=2, desc="study")
    finally:
        if collecting:
            gc.enable()
    for thread in threading.enumerate():  # the pool's threads finish their task and exit
        if thread.name.startswith("niasa"):
            thread.join(timeout=120)
            assert not thread.is_alive(), "a pool thread still works after the interrupt"
    assert 4 <= len(started) < 50, f"{len(started)} of 200 tasks ran"


# -- 8. the smaller ones ----------------------------------------------------------------------


@pytest.mark.parametrize("value", ["8.66e6", "abc", b"1", [1.0, 2.0], None, 1j])
def test_non_numbers_are_parameter_errors_naming_the_field(value):
    with pytest.raises(niasa.ParameterError, match=r"sigma.*N/m") as e:
        niasa.Dahl(value, 0.64)
    assert e.value.parameter == "sigma"


def test_numeric_strings_are_refused_everywhere():
    for make, name in [
        (lambda: STAGE.replace(mass="1.8"), "mass"),
        (lambda: niasa.Pid("1", 2, 3), "kp"),
        (lambda: niasa.profiles.point_to_point("1e-3", 1.0), "distance"),
        (lambda: niasa.simulate(STAGE, PID, MOVE, "1.0"), "duration"),
        (lambda: niasa.Start(velocity="0"), "velocity"),
    ]:
        with pytest.raises(niasa.ParameterError) as e:
            make()
        assert e.value.parameter == name


def test_positions_off_the_travel_are_parameter_errors():
    with pytest.raises(niasa.ParameterError, match=r"start\.position.*travel"):
        niasa.simulate(STAGE, PID, [0.0], 0.01, start=niasa.Start(position=5.0))
    with pytest.raises(niasa.ParameterError, match=r"reference\[0\].*travel"):
        niasa.simulate(STAGE, PID, [5.0], 0.01)
    far = niasa.profiles.point_to_point(1e-3, 1.0, start=0.2)
    with pytest.raises(niasa.ParameterError, match="travel"):
        niasa.simulate(STAGE, PID, far, 0.01)


def test_duplicate_tolerances_and_colliding_names_are_refused():
    with pytest.raises(niasa.ParameterError, match="tolerances") as e:
        niasa.campaign(STAGE, {"PID": PID}, MOVE, ONE, tolerances=[3e-9, 3e-9], progress=False)
    assert e.value.parameter == "tolerances"
    with pytest.raises(niasa.ParameterError, match="collide"):
        niasa.campaign(STAGE, {1: PID, "1": PID}, MOVE, ONE, progress=False)


def test_nan_workers_and_resamples_are_parameter_errors():
    with pytest.raises(niasa.ParameterError, match="workers"):
        niasa.campaign(STAGE, {"PID": PID}, MOVE, ONE, record=0.6, workers=float("nan"))
    res = niasa.campaign(STAGE, {"a": PID, "b": PID}, MOVE, ONE, record=0.6, progress=False)
    for bad in (float("nan"), 2.5, "10"):
        with pytest.raises(niasa.ParameterError, match="resamples"):
            res.reduction("a", "b", resamples=bad)
    with pytest.raises(niasa.ParameterError, match="workers"):
        identify.profile_study(STAGE, PID, runs=1, workers=float("nan"))


def _log_rows(n=50):
    t = np.arange(n) / 8000.0
    return [f"{a},{1e-6 * np.sin(50 * a)},{0.1 * np.cos(50 * a)}" for a in t.tolist()]


def test_load_log_reads_a_utf8_bom(tmp_path):
    p = tmp_path / "bom.csv"
    p.write_bytes(("\ufefft,position,current\n" + "\n".join(_log_rows())).encode("utf-8"))
    log = niasa.io.load_log(p)
    assert log.t.size == 50


def test_load_log_latin1_and_binary_are_log_errors(tmp_path):
    latin = tmp_path / "latin.csv"
    latin.write_bytes(("t,position [µm],current\n" + "\n".join(_log_rows())).encode("latin-1"))
    with pytest.raises(niasa.io.LogError, match="UTF-8"):
        niasa.io.load_log(latin)
    binary = tmp_path / "bin.csv"
    binary.write_bytes(bytes(range(256)) * 4)
    with pytest.raises(niasa.io.LogError):
        niasa.io.load_log(binary)
    npz = tmp_path / "bad.npz"
    npz.write_bytes(b"PK\x03\x04 not a zip")
    with pytest.raises(niasa.io.LogError, match="NPZ"):
        niasa.io.load_log(npz)


def test_load_log_rel_tol_nan_is_refused(tmp_path):
    p = tmp_path / "log.csv"
    p.write_text("t,position,current\n" + "\n".join(_log_rows()))
    with pytest.raises(niasa.ParameterError, match="rel_tol") as e:
        niasa.io.load_log(p, rel_tol=float("nan"))
    assert e.value.parameter == "rel_tol"


@pytest.mark.parametrize(
    "argv",
    [
        ["--record", "0"],
        ["--record", "nan"],
        ["--seed", "-1"],
        ["reproduce", "--seed", "-1"],
        ["reproduce", "--out", "FILE"],
        ["reproduce", "--out", "/proc/niasa/report"],
    ],
)
def test_cli_bad_arguments_exit_2_with_one_line_before_running(argv, tmp_path, capsys, monkeypatch):
    """Fails if anything is simulated or reproduced before the bad argument is reported (every
    entry point into the simulator and the report is watched, not the elapsed time)."""
    import niasa.reproduce

    afile = tmp_path / "afile"
    afile.write_text("x")
    argv = [str(afile) if a == "FILE" else a for a in argv]
    ran: list[str] = []

    def watch(name: str, fn):
        def spy(*args, **kwargs):
            ran.append(name)
            return fn(*args, **kwargs)

        return spy

    for name in ("simulate", "run_chains", "plant_response", "loop_response"):
        monkeypatch.setattr(niasa._core, name, watch(name, getattr(niasa._core, name)))
    monkeypatch.setattr(niasa.reproduce, "reproduce", watch("reproduce", niasa.reproduce.reproduce))
    assert main(argv) == 2
    assert ran == [], f"ran {ran} before refusing {argv}"
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err


def test_caught_panic_is_internal_error_without_backtrace():
    r = _python(
        """
        import niasa, niasa._core as core
        try:
            core.panic("boom")
        except niasa.InternalError as e:
            print("InternalError:", e)
        """
    )
    assert r.returncode == 0, r.stderr
    assert "InternalError:" in r.stdout and "boom" in r.stdout and "errors.rs" in r.stdout
    assert r.stderr == ""


def test_usize_field_of_2_pow_64_names_the_field():
    for name in ("substeps", "delay_samples"):
        with pytest.raises(niasa.ParameterError, match=name) as e:
            STAGE.replace(**{name: 2**64})
        assert e.value.parameter == name
