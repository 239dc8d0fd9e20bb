"""niasa.tune: the sampler loop, its determinism and resumption, the constraints, validation."""

from __future__ import annotations

import dataclasses

import niasa
import numpy as np
import pytest
from niasa.campaigns import constraints as cons
from niasa.campaigns.laws import tunable
from niasa.campaigns.sweep import exploring
from niasa.campaigns.tune import minimize, score

SPACE = {"a": (0.0, 1.0), "b": (0.01, 10.0, "log")}
OPT = {"a": 0.3, "b": 2.0}


def toy(cands: list[dict[str, float]]) -> list[dict[str, float]]:
    """A bowl with its minimum 0 at a = 0.3, b = 2; infeasible where a > 0.9."""
    return [
        {
            "value": (c["a"] - OPT["a"]) ** 2 + np.log(c["b"] / OPT["b"]) ** 2,
            "violation": max(0.0, c["a"] - 0.9),
        }
        for c in cands
    ]


pytest.importorskip("optuna")


@pytest.mark.parametrize("sampler", ["tpe", "de"])
def test_toy_objective_reaches_its_optimum(sampler: str) -> None:
    """Fails if the sampler loop (TPE or the DE fallback) does not find the known minimum of a
    two-parameter bowl within its budget, or an infeasible trial is taken as best."""
    h = minimize(toy, SPACE, 120, seed=3, sampler=sampler)
    assert len(h) >= 100
    best = h[h["feasible"]].loc[h[h["feasible"]]["value"].idxmin()]
    assert best["a"] == pytest.approx(OPT["a"], abs=0.08)
    assert best["b"] == pytest.approx(OPT["b"], rel=0.25)
    assert not h.loc[h["a"] > 0.9, "feasible"].any()


def test_same_seed_same_trials_and_resume_equals_uninterrupted(tmp_path) -> None:
    """Fails if a seed does not fix the trials, or a study resumed from its journal and the
    saved sampler state differs from one run straight through (optuna does not store the
    sampler's state: it must be saved beside the journal)."""
    straight = minimize(toy, SPACE, 24, seed=5)
    again = minimize(toy, SPACE, 24, seed=5)
    assert straight.equals(again)
    other = minimize(toy, SPACE, 24, seed=6)
    assert not np.allclose(straight["a"], other["a"])
    store = tmp_path / "study.journal"
    first = minimize(toy, SPACE, 12, seed=5, storage=store)
    assert (tmp_path / "study.journal.sampler.pkl").exists()
    resumed = minimize(toy, SPACE, 24, seed=5, storage=store)
    assert first[["a", "b", "value"]].equals(resumed[["a", "b", "value"]].iloc[:12])
    np.testing.assert_array_equal(resumed["a"], straight["a"])
    np.testing.assert_array_equal(resumed["value"], straight["value"])


def test_resume_without_sampler_state_is_refused(tmp_path) -> None:
    """Fails if a journal whose sampler state is lost is resumed silently (the trials would
    differ from an uninterrupted run)."""
    store = tmp_path / "s.journal"
    minimize(toy, SPACE, 4, seed=1, storage=store)
    (tmp_path / "s.journal.sampler.pkl").unlink()
    with pytest.raises(niasa.ParameterError, match="sampler state"):
        minimize(toy, SPACE, 8, seed=1, storage=store)


def test_score_counts_unsettled_steps() -> None:
    """Fails if an objective drops unsettled steps instead of counting them at the record."""
    t = np.array([0.1, 0.2, np.nan, 0.3])
    assert score(t, 1.0, "mean") == pytest.approx(0.4)
    assert score(t, 1.0, "p95") == 1.0
    assert score(t, 1.0, "cvar") == 1.0


@pytest.fixture(scope="module")
def setup():
    stage = niasa.Stage.als130h()
    pid = niasa.tunings.factory(stage)
    move = niasa.profiles.point_to_point(1e-4, 1.0)
    return stage, pid, move


def test_prerolling_loop_at_zero_stiffness_is_the_cores(setup) -> None:
    """Fails if the pre-rolling linearisation's loop (the core's ZOH plant brought back to
    continuous time, the spring added, the discrete PID closed around it) is not niasa-core's
    friction-free closed loop at k = 0, or the continuous plant is not the rigid body."""
    stage, pid, _ = setup
    mine = np.sort_complex(cons.prerolling_poles(stage, pid, 0.0))
    core = np.sort_complex(niasa.frequency.closed_loop_poles(stage, pid))
    np.testing.assert_allclose(mine, core, atol=1e-7)
    a_c, b_cmd, _, _, _ = cons._continuous(dataclasses.replace(stage, current_bandwidth=None))
    np.testing.assert_allclose(a_c[0], [0.0, 1.0], atol=1e-6)
    assert b_cmd[1] == pytest.approx(stage.force_constant * 0 + 1.0 / stage.mass, rel=1e-6)


def test_constraints_reject_an_unstable_point_before_any_campaign(setup, monkeypatch) -> None:
    """Fails if a candidate with no sliding phase margin (kp × 50) costs a campaign: the
    constraints must be checked first, and a space with no feasible point is an error."""
    stage, pid, move = setup
    calls = []
    import niasa.campaigns.run as run

    real = run.campaign
    monkeypatch.setattr(run, "campaign", lambda *a, **k: calls.append(1) or real(*a, **k))

    def build(gain: float):
        return stage, dataclasses.replace(pid, kp=pid.kp * gain)

    verdict = cons.check(stage, build(50.0)[1])
    assert not verdict.ok and "phase margin" in verdict.why
    assert cons.check(stage, pid).ok
    with pytest.raises(niasa.ParameterError, match="none of the"):
        niasa.tune(build, {"gain": (40.0, 60.0)}, move, budget=4, progress=False)
    assert calls == []


def test_prerolling_constraint_reads_the_niasa_gain(setup) -> None:
    """Fails if NIASA's pre-rolling integral gain ki + σ̂/τ_d is not what the pre-rolling check
    linearises: a much larger σ̂/τ_d must raise the pole radius."""
    stage, pid, _ = setup
    soft = niasa.Niasa.for_stage(pid, stage, 0.46, tau_d=0.01)
    hard = niasa.Niasa.for_stage(pid, stage, 4.0, tau_d=0.002)
    assert cons.prerolling_radius(stage, hard) > cons.prerolling_radius(stage, soft)


def test_prerolling_constraint_accepts_the_paper_and_rejects_a_hunting_loop(
    setup, monkeypatch
) -> None:
    """Fails if the pre-rolling check rejects the factory PID or the paper's setting (which
    the maps show settling), passes σ̂ = σ with τ_d = 2 ms (which hunts: 364 Hz, 20 nm, in
    tests/test_sweep.py), puts that loop's unstable pair away from the simulated hunting, or
    lets a tune spend a campaign on it. The two-sided spring at k = 2σ (the check before) read
    the paper's setting unstable."""
    stage, pid, move = setup
    paper = niasa.Niasa.for_stage(pid, stage)
    hunting = niasa.Niasa.for_stage(pid, stage, 1.0, tau_d=2e-3)
    assert cons.prerolling_radius(stage, pid) < 1.0
    assert cons.prerolling_radius(stage, paper) < 1.0
    assert cons.prerolling_radius(stage, hunting) > 1.0
    sigma = stage.friction.presliding_stiffness
    gain = pid.ki + hunting.sigma_hat / hunting.tau_d
    poles = cons.prerolling_poles(stage, hunting, sigma, gain)
    worst = poles[np.argmax(np.abs(poles))]
    assert abs(worst) > 1.0
    assert abs(np.angle(worst)) * stage.sample_rate / (2 * np.pi) == pytest.approx(364.0, rel=0.1)
    old = cons.prerolling_poles(stage, paper, 2 * sigma, pid.ki + 2 * paper.sigma_hat / 0.01)
    assert np.max(np.abs(old)) > 1.0  # why the two-sided 2σ spring was no certificate
    verdict = cons.check(stage, hunting, ("sliding_margin", "prerolling"))
    assert not verdict.ok and "pre-rolling" in verdict.why
    import niasa.campaigns.run as run

    calls = []
    real = run.campaign
    monkeypatch.setattr(run, "campaign", lambda *a, **k: calls.append(1) or real(*a, **k))
    with pytest.raises(niasa.ParameterError, match="none of the"):
        niasa.tune(
            lambda tau_d: (stage, niasa.Niasa.for_stage(pid, stage, 1.0, tau_d=tau_d)),
            {"tau_d": (2e-3, 2.2e-3)},
            move,
            budget=4,
            constraints=("prerolling",),
            progress=False,
        )
    assert calls == []


def test_dahl_hysteresis_loss_is_the_closed_form_of_the_docs() -> None:
    """Fails if the steady Dahl loop's energy loss per cycle, integrated numerically from
    dF/dx = σ (1 − F sgn(ẋ)/fc), is not 4 fc ℓ (a/ℓ − tanh(a/ℓ)) (ℓ = fc/σ), or its amplitude
    not fc tanh(a/ℓ): the damping the pre-rolling check's docstring says it leaves out."""
    from scipy.integrate import solve_ivp

    sigma, fc = 8.66e6, 0.64
    ell = fc / sigma
    for a in (0.05 * ell, 0.5 * ell, 3.0 * ell):
        f_hi = fc * np.tanh(a / ell)
        up = solve_ivp(
            lambda x, f: sigma * (1 - f / fc),
            (-a, a),
            [-f_hi],
            rtol=1e-11,
            atol=1e-16,
            dense_output=True,
        )
        assert up.y[0, -1] == pytest.approx(f_hi, rel=1e-8)
        x = np.linspace(-a, a, 20001)
        f_up = up.sol(x)[0]
        f_down = -f_up[::-1]  # the down-stroke mirrors the up-stroke
        loss = np.trapezoid(f_up - f_down, x)
        assert loss == pytest.approx(4 * fc * ell * (a / ell - np.tanh(a / ell)), rel=1e-6)


def test_prerolling_check_holds_the_disturbance_observers_dynamics(setup) -> None:
    """Fails if the pre-rolling check leaves out a disturbance observer's own dynamics: an
    observer whose nominal mass is a sixth of the stage's, Q at 800 Hz, reads unstable (its base
    PID alone reads stable) and the simulated friction-free stage runs away; the matched mass
    reads stable and settles."""
    stage, pid, _ = setup
    dob = tunable(stage, pid)["DOB"].make(fraction=0.5)
    wrong = dataclasses.replace(dob, bandwidth_hz=800.0, mass=0.3)
    right = dataclasses.replace(dob, bandwidth_hz=800.0)
    assert cons.prerolling_radius(stage, wrong) > 1.0
    assert cons.prerolling_radius(stage, niasa.control.base_pid(wrong)) < 1.0
    assert cons.prerolling_radius(stage, right) < 1.0
    free = dataclasses.replace(stage, friction=None, sensor_noise=0.0, force_noise=0.0)
    move = niasa.profiles.point_to_point(1e-6, 1.0)
    with pytest.raises(niasa.DivergenceError):
        niasa.simulate(free, wrong, move, move.duration + 1.0, seed=0)
    settled = niasa.simulate(free, right, move, move.duration + 0.3, seed=0)
    assert np.isfinite(settled.settling_time(3e-9))


def test_sliding_margin_holds_the_disturbance_observers_dynamics(setup) -> None:
    """Fails if the sliding-margin constraint reads only a disturbance observer's base PID, or
    if the state-space loop it reads is assembled wrong: on the friction-free, noise-free
    stage the loop (base PID and observer, broken at the plant's force input) equals the loop
    the simulator measures by swept sine to 1e-9, and equals :func:`niasa.linear_loop` for a
    PID; an observer at twice the crossover of the high-performance PID (base margin 50°)
    reads below 30° and is rejected before any campaign."""
    stage, _, _ = setup
    pid = niasa.tunings.high_performance(stage)
    free = stage.replace(friction=None, sensor_noise=0.0, force_noise=0.0, encoder_resolution=0.0)
    dob = dataclasses.replace(tunable(stage, pid)["DOB"].make(fraction=0.5), bandwidth_hz=300.0)
    freqs = [20.0, 80.0, 200.0, 600.0, 1500.0]
    for c in (pid, dob):
        measured = niasa.loop_transmission(free, c, 0.01, freqs, noise=False, workers=1)
        model = cons.sliding_loop(free, c, measured.freqs).L
        assert np.max(np.abs(measured.L / model - 1)) < 1e-9, type(c).__name__
    grid = np.geomspace(1.0, 3000.0, 200)
    assert np.allclose(
        cons.sliding_loop(stage, pid, grid).L, niasa.linear_loop(stage, pid, grid).L, rtol=1e-12
    )
    fast = tunable(stage, pid)["DOB"].make(fraction=2.0)
    assert cons.phase_margin(stage, pid) > 49.0
    assert cons.phase_margin(stage, fast) < 30.0
    verdict = cons.check(stage, fast)
    assert not verdict.ok and "sliding phase margin" in verdict.why


@pytest.fixture(scope="module")
def tiny_tune(setup):
    stage, pid, move = setup
    law = tunable(stage, pid)["PID+NIASA"]

    def build(**p):
        return stage, law.make(**p)

    kwargs = dict(
        pattern=niasa.StepPattern(1, 1, 2),
        budget=4,
        record=0.25,
        validation_pattern=niasa.StepPattern(1, 1, 3),
        tolerance=10e-9,
        progress=False,
    )
    return build, law, move, kwargs


def test_tune_is_deterministic_over_workers_and_validates_out_of_sample(tiny_tune) -> None:
    """Fails if the trials or the best depend on the worker count, or the validation reuses
    the training draws (its friction must be drawn from validation_seed, disjoint)."""
    build, law, move, kwargs = tiny_tune
    one = niasa.tune(build, law.space, move, workers=1, baseline=law.default, **kwargs)
    two = niasa.tune(build, law.space, move, workers=2, baseline=law.default, **kwargs)
    cols = [*law.space, "value"]
    assert one.history[cols].equals(two.history[cols])
    assert one.best == two.best
    val = one.validation.results["nominal"]
    assert set(val.controllers) == {"tuned", "baseline"}
    assert val.settings["seed"] == 1
    with exploring():  # the tuned model may sit above the stage's (a ModelWarning)
        train = niasa.campaign(
            build(**one.best)[0],
            {"x": build(**one.best)[1]},
            move,
            niasa.StepPattern(1, 1, 3),
            tolerances=[10e-9],
            record=0.25,
            in_position_window=0.25,
            seed=0,
            progress=False,
        )
    assert not set(train.steps["sigma"]) & set(val.steps["sigma"])
    with pytest.raises(niasa.ParameterError, match="validation_seed"):
        niasa.tune(build, law.space, move, validation_seed=0, **kwargs)


def test_equal_model_information_defaults_are_the_shootouts(setup) -> None:
    """Fails if a law's tunable form at its default parameters is not the controller the
    shoot-out runs (compensators.defaults): the tuned and the default laws would differ in
    more than their parameters."""
    stage, pid, _ = setup
    laws = tunable(stage, pid)
    ref = niasa.compensators.defaults(stage, pid)
    for name, law in laws.items():
        assert repr(law.make(**law.default)) == repr(ref[name]), name
    for name in ("PID+NIASA", "friction FF", "friction observer"):
        assert {"sigma_ratio", "fc_ratio"} <= set(laws[name].space), name


def test_cli_tune_exports_a_loadable_controller(tmp_path, capsys) -> None:
    """Fails if ``niasa tune`` does not tune, validate and write the tuned controller as a
    TOML file that loads back to the printed parameters, or a bad law is not a one-line
    usage error (exit code 2)."""
    from niasa.cli import main

    out = tmp_path / "tuned.toml"
    hist = tmp_path / "history.csv"
    args = ["tune", "--budget", "2", "--passes", "1", "--validation-passes", "1"]
    args += ["--record", "0.3", "--distance", "1e-4", "--jobs", "1"]
    assert main([*args, "--controller-out", str(out), "--out", str(hist)]) == 0
    text = capsys.readouterr().out
    assert "validation" in text and out.exists() and hist.exists()
    back = niasa.Niasa.load(out)
    assert back.tau_d > 0 and back.sigma_hat > 0
    assert main(["tune", "--law", "nonsense"]) == 2
    assert "--law" in capsys.readouterr().err
