"""`tune`: a law's parameters tuned on paired training campaigns, validated on disjoint draws.

Every trial is a candidate ``build(**params) -> (stage, controller)``; its linear constraints
(:mod:`niasa.campaigns.constraints`) are checked first, and only a feasible candidate costs a
campaign. Trials run in fixed batches (``batch`` candidates per :func:`niasa.campaign`, one
controller each, the same training draws and noise for all), so the trials, the best and every
number are the same for any number of workers. The sampler is optuna's TPE, seeded, resumable
through a journal file with the sampler's state saved beside it (optuna does not store it);
without optuna, scipy's differential evolution. The best candidate is re-run on the validation
campaign (``validation_seed``, disjoint draws and noise), so that a reported gain is out of
sample.
"""

from __future__ import annotations

import math
import os
import pickle
import time
from collections.abc import Callable, Mapping
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike

from niasa import _checks
from niasa._files import atomic_write
from niasa.campaigns.censored import km_quantile, restricted
from niasa.campaigns.constraints import check
from niasa.campaigns.pattern import StepPattern
from niasa.campaigns.sweep import _built, exploring, run_points
from niasa.errors import ParameterError
from niasa.metrics import DEFAULT_TOLERANCES, tolerance_label

if TYPE_CHECKING:
    import pandas as pd
    from matplotlib.figure import Figure

    from niasa.campaigns.shootout import ShootoutResult

__all__ = ["OBJECTIVES", "TuningResult", "minimize", "score", "tune"]

OBJECTIVES: tuple[str, ...] = ("mean", "p95", "cvar")
"""Objectives of :func:`tune`: the restricted mean, the Kaplan–Meier 95th percentile (capped at
the record) and the CVaR (the mean of the worst 10 %) of settling at the tolerance."""

CVAR_SHARE: float = 0.1
"""Share of the worst steps the CVaR averages."""

TRAINING_PATTERN = StepPattern(3, 3, 4)
"""The default training steps of every trial (24 steps: small, the budget is in trials)."""

BATCH = 4
"""Candidates per training campaign (fixed: the trials do not depend on the worker count)."""

Space = Mapping[str, tuple[float, float] | tuple[float, float, str]]


def score(times: ArrayLike, record: float, objective: str) -> float:
    """The objective [s] of settling ``times`` [s] (NaN: unsettled, counted at ``record``)."""
    t = np.asarray(times, dtype=np.float64)
    r = restricted(t, record)
    if objective == "mean":
        return float(np.mean(r))
    if objective == "p95":
        return float(min(km_quantile(t, record, 0.95), record))
    if objective == "cvar":
        k = max(1, math.ceil(CVAR_SHARE * r.size))
        return float(np.mean(np.sort(r)[-k:]))
    raise ParameterError(
        f"invalid objective = {objective!r}: must be one of {list(OBJECTIVES)}", "objective"
    )


def _space(space: Space) -> dict[str, tuple[float, float, bool]]:
    if not isinstance(space, Mapping) or not space:
        raise ParameterError(
            "invalid space: need a mapping name -> (low, high) or (low, high, 'log')", "space"
        )
    out = {}
    for name, spec in space.items():
        if not (isinstance(spec, tuple | list) and len(spec) in (2, 3)):
            raise ParameterError(
                f"invalid space[{name!r}] = {spec!r}: must be (low, high) or (low, high, 'log')",
                "space",
            )
        low, high = float(spec[0]), float(spec[1])
        log = len(spec) == 3 and spec[2] == "log"
        if len(spec) == 3 and spec[2] not in ("log", "linear"):
            raise ParameterError(
                f"invalid space[{name!r}]: the third item must be 'log' or 'linear'", "space"
            )
        if not (np.isfinite(low) and np.isfinite(high) and low < high and (low > 0 or not log)):
            raise ParameterError(
                f"invalid space[{name!r}] = {spec!r}: need finite low < high (> 0 for 'log')",
                "space",
            )
        out[str(name)] = (low, high, log)
    return out


class _Trials:
    """Runs batches of candidates: constraints first, then one training campaign per plant."""

    def __init__(
        self,
        build: Callable[..., tuple[Any, Any]],
        move: Any,
        plants: dict[str, Any] | None,
        constraints: tuple[str, ...],
        objective: str,
        tolerance: float,
        record: float,
        noise_weight: float,
        args: dict[str, Any],
    ) -> None:
        self.build, self.move, self.plants = build, move, plants
        self.constraints, self.objective = constraints, objective
        self.tolerance, self.record, self.noise_weight = tolerance, record, noise_weight
        self.args = args
        self.check_seconds = 0.0
        self.campaign_seconds = 0.0
        self.run_seconds = 0.0

    def run(self, cands: list[dict[str, float]]) -> list[dict[str, Any]]:
        t0 = time.perf_counter()
        try:
            return self._run(cands)
        finally:
            self.run_seconds += time.perf_counter() - t0

    def _run(self, cands: list[dict[str, float]]) -> list[dict[str, Any]]:
        t0 = time.perf_counter()
        built = [_built(self.build, p) for p in cands]
        verdicts = [check(s, c, self.constraints) for s, c in built]
        self.check_seconds += time.perf_counter() - t0
        rows: list[dict[str, Any]] = []
        for p, v in zip(cands, verdicts, strict=True):
            rows.append(
                {
                    **p,
                    "value": self.record,
                    "feasible": v.ok,
                    "violation": v.violation,
                    "why": v.why,
                    "phase_margin": v.phase_margin,
                    "prerolling_radius": v.radius,
                    "outcome": "rejected" if not v.ok else "",
                }
            )
        ok = [i for i, v in enumerate(verdicts) if v.ok]
        if ok:
            t1 = time.perf_counter()
            plants = self.plants or {"nominal": None}
            values = np.zeros((len(ok), len(plants)))
            noise = np.zeros((len(ok), len(plants)))
            lab = tolerance_label(self.tolerance)
            for j, plant in enumerate(plants.values()):
                pts = [(built[i][0] if plant is None else plant, built[i][1]) for i in ok]
                with exploring():
                    results = run_points(pts, self.move, self.args, None)
                for n, (i, res) in enumerate(zip(ok, results, strict=True)):
                    if res is None:
                        values[n, j], noise[n, j] = self.record, np.nan
                        rows[i]["outcome"] = "diverged"
                        continue
                    name = f"p{n}"
                    steps = res.steps.iloc[res.rows_of(name)]
                    values[n, j] = score(
                        steps[f"settling_{lab}"].to_numpy(), self.record, self.objective
                    )
                    ip = steps["in_position_noise"].to_numpy()
                    noise[n, j] = np.nanmean(ip) if np.isfinite(ip).any() else np.nan
            for n, i in enumerate(ok):
                ip = float(np.nanmean(noise[n])) if np.isfinite(noise[n]).any() else math.nan
                pen = self.noise_weight * (ip if np.isfinite(ip) else self.tolerance)
                rows[i]["value"] = float(np.mean(values[n])) + pen
                rows[i]["in_position_noise"] = ip
                for j, name in enumerate(plants):
                    rows[i][f"value_{name}"] = float(values[n, j])
                rows[i]["outcome"] = rows[i]["outcome"] or "run"
            self.campaign_seconds += time.perf_counter() - t1
        return rows


def _constraint_of(trial: Any) -> list[float]:
    """optuna < 5's constraints_func: the stored violation (> 0: infeasible); optuna 5 takes
    it through ``Trial.set_constraint``."""
    return [float(trial.user_attrs.get("violation", 0.0))]


def _journal(path: str) -> Any:
    import optuna

    try:
        from optuna.storages.journal import JournalFileBackend

        backend = JournalFileBackend(path)
    except ImportError:  # optuna < 4
        backend = optuna.storages.JournalFileStorage(path)
    return optuna.storages.JournalStorage(backend)


def minimize(
    evaluate: Callable[[list[dict[str, float]]], list[dict[str, Any]]],
    space: Space,
    budget: int,
    *,
    seed: int = 0,
    sampler: str = "tpe",
    storage: str | os.PathLike[str] | None = None,
    batch: int = BATCH,
) -> pd.DataFrame:
    """The sampler loop of :func:`tune`, over any ``evaluate(candidates) -> rows`` (each row a
    dict with ``value`` and ``violation``, > 0 when infeasible): ``budget`` trials in batches
    of ``batch``. Returns the history (one row per trial, in trial order: the parameters and
    the row's items)."""
    import pandas as pd

    spec = _space(space)
    if sampler == "tpe":
        rows = _run_tpe(evaluate, spec, budget, seed, storage, batch)
    elif sampler == "de":
        rows = _run_de(evaluate, spec, budget, seed, batch)
    else:
        raise ParameterError(f"invalid sampler = {sampler!r}: must be 'tpe' or 'de'", "sampler")
    history = pd.DataFrame(rows)
    history.insert(0, "trial", np.arange(len(history)))
    history["feasible"] = history["violation"].to_numpy(dtype=float) <= 0
    return history


def _run_tpe(
    evaluate: Callable[[list[dict[str, float]]], list[dict[str, Any]]],
    space: dict[str, tuple[float, float, bool]],
    budget: int,
    seed: int,
    storage: str | os.PathLike[str] | None,
    batch: int,
) -> list[dict[str, Any]]:
    import optuna
    from optuna.distributions import BaseDistribution, FloatDistribution
    from optuna.trial import TrialState

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    dists: dict[str, BaseDistribution] = {
        k: FloatDistribution(lo, hi, log=log) for k, (lo, hi, log) in space.items()
    }
    path = None if storage is None else os.fspath(storage)
    state = None if path is None else path + ".sampler.pkl"
    sampler = None
    if state is not None and os.path.exists(state):
        with open(state, "rb") as f:
            sampler = pickle.load(f)
    elif path is not None and os.path.exists(path) and os.path.getsize(path) > 0:
        raise ParameterError(
            f"invalid storage = {path}: it holds a study but no sampler state beside it "
            f"({state}); the study cannot be resumed as it ran",
            "storage",
        )
    modern = hasattr(optuna.trial.Trial, "set_constraint")  # optuna >= 5
    if sampler is None:
        old: dict[str, Any] = {} if modern else {"constraints_func": _constraint_of}
        sampler = optuna.samplers.TPESampler(seed=seed, n_startup_trials=min(10, budget), **old)
    study = optuna.create_study(
        study_name="niasa-tune",
        storage=None if path is None else _journal(path),
        sampler=sampler,
        direction="minimize",
        load_if_exists=True,
    )
    extra: dict[int, dict[str, Any]] = {}

    def save_state() -> None:
        if state is not None:
            with atomic_write(state, "wb") as f:
                pickle.dump(study.sampler, f)

    def tell(asked: list[Any]) -> None:
        rows = evaluate([dict(t.params) for t in asked])
        for t, row in zip(asked, rows, strict=True):
            t.set_user_attr("violation", float(row["violation"]))
            if modern:
                t.set_constraint("violation", float(row["violation"]))
            study.tell(t, float(row["value"]))
            extra[t.number] = row

    # Trials asked but not told when an earlier run stopped: run them now (their parameters
    # are stored, and the sampler's state was saved after they were asked).
    pending = study.get_trials(deepcopy=False, states=(TrialState.RUNNING,))
    if pending:
        tell([optuna.trial.Trial(study, t._trial_id) for t in pending])
        save_state()
    while True:
        n = len(study.get_trials(deepcopy=False, states=(TrialState.COMPLETE,)))
        if n >= budget:
            break
        asked = [study.ask(dists) for _ in range(min(batch, budget - n))]
        save_state()
        tell(asked)
        save_state()
    out = []
    for t in study.get_trials(deepcopy=False, states=(TrialState.COMPLETE,)):
        row = {k: float(v) for k, v in t.params.items()}
        row.update(extra.get(t.number, {"value": t.value, "violation": t.user_attrs["violation"]}))
        out.append(row)
    return out


def _run_de(
    evaluate: Callable[[list[dict[str, float]]], list[dict[str, Any]]],
    space: dict[str, tuple[float, float, bool]],
    budget: int,
    seed: int,
    batch: int,
) -> list[dict[str, Any]]:
    from scipy.optimize import differential_evolution

    names = list(space)
    dim = len(names)
    popsize = max(1, max(5, min(budget, 4 * dim)) // dim)
    maxiter = max(0, budget // (popsize * dim) - 1)
    bounds = [(math.log(lo), math.log(hi)) if log else (lo, hi) for lo, hi, log in space.values()]
    out: list[dict[str, Any]] = []

    def params(x: np.ndarray) -> dict[str, float]:
        return {k: float(math.exp(v) if space[k][2] else v) for k, v in zip(names, x, strict=True)}

    def func(xs: np.ndarray) -> np.ndarray:
        cands = [params(xs[:, j]) for j in range(xs.shape[1])]
        rows: list[dict[str, Any]] = []
        for k in range(0, len(cands), batch):
            rows.extend(evaluate(cands[k : k + batch]))
        out.extend({**c, **r} for c, r in zip(cands, rows, strict=True))
        return np.array([r["value"] + r["violation"] for r in rows])

    differential_evolution(
        func,
        bounds,
        seed=seed,
        popsize=popsize,
        maxiter=maxiter,
        polish=False,
        vectorized=True,
        updating="deferred",
        init="latinhypercube",
        tol=0.0,
        atol=0.0,
    )
    return out


def tune(
    build: Callable[..., tuple[Any, Any]],
    space: Space,
    move: Any,
    pattern: StepPattern | None = None,
    friction: Any = None,
    *,
    objective: str = "mean",
    tolerance: float = 3e-9,
    budget: int = 40,
    plants: Mapping[str, Any] | None = None,
    constraints: tuple[str, ...] = ("sliding_margin",),
    seed: int = 0,
    validation_seed: int = 1,
    validation_pattern: StepPattern | None = None,
    validation_tolerances: ArrayLike = DEFAULT_TOLERANCES,
    baseline: Mapping[str, float] | None = None,
    validate: bool = True,
    record: float = 1.0,
    noise_weight: float = 0.0,
    sampler: str = "auto",
    batch: int = BATCH,
    storage: str | os.PathLike[str] | None = None,
    executor: Any = None,
    workers: int | None = None,
    progress: bool | None = None,
) -> TuningResult:
    """Tune ``build``'s parameters over ``space`` on training campaigns; validate the best.

    Parameters
    ----------
    build : callable
        ``build(**params) -> (stage, controller)``; the stage is the nominal one the
        constraints are checked on (and the plant when ``plants`` is None).
    space : mapping
        ``name -> (low, high)`` or ``(low, high, "log")`` per parameter (in its own unit).
    move, friction : as :func:`niasa.campaign`
    pattern : StepPattern, default StepPattern(3, 3, 4)
        The training steps of every trial (the same draws and noise for all).
    objective : {"mean", "p95", "cvar"}
        The restricted mean, Kaplan–Meier p95 or CVaR (worst 10 %) of settling [s] at
        ``tolerance`` [m], unsettled steps counted at the record; averaged
        over the plants.
    budget : int, default 40
        Trials (candidates rejected by the constraints count: they cost no campaign).
    plants : mapping of str to Stage, optional
        The plants every trial runs on (the controller from ``build``); default the built stage.
    constraints : tuple of str
        Of :data:`niasa.campaigns.constraints.CONSTRAINTS`: ``"sliding_margin"`` (at least 30°
        of phase margin on the friction-free loop, a disturbance observer's own dynamics
        included) and ``"prerolling"`` (a stable pre-rolling linearisation), checked before a
        trial's campaign.
    seed, validation_seed : int
        Training and validation seeds (draws and noise); must differ.
    validation_pattern : StepPattern, default StepPattern() (250 steps)
    validation_tolerances : array_like
        Tolerances [m] of the validation campaigns.
    baseline : mapping, optional
        Parameters of a reference setting, validated beside the best (``"baseline"``).
    validate : bool, default True
        Run the validation campaign (False: ``validation`` is None, e.g. when the caller
        validates several tuned laws together on the same draws).
    record : float, default 1.0
        Record after each move [s].
    noise_weight : float, default 0
        Penalty [s/m] per metre of in-position noise added to the objective.
    sampler : {"auto", "tpe", "de"}
        optuna TPE ("auto": when optuna is installed) or scipy's differential evolution.
    batch : int, default 4
        Candidates asked together and run in one training campaign (a fixed number: the
        trials do not depend on the worker count; larger batches cost fewer campaigns, smaller
        ones let TPE learn sooner).
    storage : path, optional
        optuna journal file (TPE only); the sampler's state goes to ``<storage>.sampler.pkl``.
        A rerun with the same storage resumes (and extends to a larger ``budget``).
    executor, workers, progress : as :func:`niasa.campaign`

    Returns
    -------
    TuningResult
    """
    spec = _space(space)
    if objective not in OBJECTIVES:
        raise ParameterError(
            f"invalid objective = {objective!r}: must be one of {list(OBJECTIVES)}", "objective"
        )
    if not (isinstance(budget, int | np.integer) and budget >= 1):
        raise ParameterError(f"invalid budget = {budget!r}: must be an int >= 1", "budget")
    seed, validation_seed = _checks.seed(seed), _checks.seed(validation_seed, "validation_seed")
    if seed == validation_seed:
        raise ParameterError(
            f"invalid validation_seed = {validation_seed}: equal to seed, the validation draws "
            "would be the training draws",
            "validation_seed",
        )
    if sampler == "auto":
        try:
            import optuna  # noqa: F401

            sampler = "tpe"
        except ImportError:
            sampler = "de"
    if sampler not in ("tpe", "de"):
        raise ParameterError(
            f"invalid sampler = {sampler!r}: must be 'auto', 'tpe' or 'de'", "sampler"
        )
    if sampler == "de" and storage is not None:
        raise ParameterError(
            "invalid storage: resumable studies need optuna's TPE (sampler='tpe')", "storage"
        )
    window = min(0.5, float(record))
    args = {
        "pattern": TRAINING_PATTERN if pattern is None else pattern,
        "friction": friction,
        "tolerances": [tolerance],
        "seed": seed,
        "record": record,
        "in_position_window": window,
        "executor": executor,
        "workers": workers,
        "progress": progress,
    }
    trials = _Trials(
        build,
        move,
        None if plants is None else dict(plants),
        tuple(constraints),
        objective,
        float(tolerance),
        float(record),
        float(noise_weight),
        args,
    )
    start = time.perf_counter()
    history = minimize(trials.run, space, int(budget), seed=seed, sampler=sampler, storage=storage)
    elapsed = time.perf_counter() - start
    feasible = history[history["feasible"].astype(bool)]
    if feasible.empty:
        raise ParameterError(
            f"invalid space: none of the {len(history)} trials meets the constraints "
            f"{list(constraints)} (e.g. {history['why'].iloc[0]})",
            "space",
        )
    best_row = feasible.loc[feasible["value"].idxmin()]
    best = {k: float(best_row[k]) for k in spec}
    validation = None
    if validate:
        with exploring():
            validation = _validate(
                build,
                best,
                baseline,
                move,
                validation_pattern,
                friction,
                validation_tolerances,
                validation_seed,
                record,
                plants,
                executor,
                workers,
                progress,
            )
    timing = {
        "seconds": elapsed,
        "constraint_seconds": trials.check_seconds,
        "campaign_seconds": trials.campaign_seconds,
        "sampler_seconds": elapsed - trials.run_seconds,
    }
    settings = {
        "objective": objective,
        "tolerance": float(tolerance),
        "budget": int(budget),
        "seed": seed,
        "validation_seed": validation_seed,
        "sampler": sampler,
        "batch": int(batch),
        "constraints": list(constraints),
        "record": float(record),
        "space": {k: list(v) for k, v in spec.items()},
    }
    return TuningResult(best, float(best_row["value"]), history, validation, settings, timing)


def _validate(
    build: Callable[..., tuple[Any, Any]],
    best: dict[str, float],
    baseline: Mapping[str, float] | None,
    move: Any,
    pattern: StepPattern | None,
    friction: Any,
    tolerances: ArrayLike,
    seed: int,
    record: float,
    plants: Mapping[str, Any] | None,
    executor: Any,
    workers: int | None,
    progress: bool | None,
) -> ShootoutResult:
    """The best (and the baseline) on the validation campaign of every plant."""
    from niasa.campaigns.run import campaign
    from niasa.campaigns.shootout import ShootoutResult

    stage, ctrl = _built(build, best)
    ctrls = {"tuned": ctrl}
    if baseline is not None:
        ctrls["baseline"] = _built(build, dict(baseline))[1]
    window = min(0.5, float(record))
    out = {}
    for name, plant in (plants or {"nominal": stage}).items():
        out[name] = campaign(
            plant,
            ctrls,
            move,
            StepPattern() if pattern is None else pattern,
            friction,
            tolerances,
            seed,
            record=record,
            in_position_window=window,
            executor=executor,
            workers=workers,
            progress=progress,
        )
    return ShootoutResult(out)


class TuningResult:
    """Results of :func:`niasa.tune`.

    Attributes
    ----------
    best : dict
        The best feasible parameters (on the training campaigns).
    best_value : float
        Their training objective [s].
    history : pandas.DataFrame
        One row per trial: the parameters, ``value`` [s] (the objective; the record for a
        rejected or diverged candidate), ``feasible``, ``violation``, ``why``,
        ``phase_margin`` [deg], ``prerolling_radius`` [-], ``value_<plant>`` [s].
    validation : ShootoutResult or None
        The best (``"tuned"``) and the baseline, if given, on the validation draws of every
        plant (out of sample); None when tuned with ``validate=False``.
    settings : dict
        What the tuning ran with.
    timing : dict
        ``seconds`` of the whole tuning (without the validation), of the constraint checks
        (``constraint_seconds``), of the training campaigns (``campaign_seconds``) and of the
        sampler (``sampler_seconds``: asking, telling, saving its state).
    """

    def __init__(
        self,
        best: dict[str, float],
        best_value: float,
        history: pd.DataFrame,
        validation: ShootoutResult | None,
        settings: dict[str, Any],
        timing: dict[str, float],
    ) -> None:
        self.best = best
        self.best_value = best_value
        self.history = history
        self.validation = validation
        self.settings = settings
        self.timing = timing

    def plot(self, *, ax: Any = None) -> Figure:
        """The objective of every trial and the best so far [ms]."""
        from niasa._plot import figure_and_axes

        fig, ax = figure_and_axes(ax)
        h = self.history
        ok = h["feasible"].astype(bool).to_numpy()
        v = h["value"].to_numpy(dtype=float) * 1e3
        ax.plot(h["trial"][ok], v[ok], "o", ms=4, label="trial")
        ax.plot(h["trial"][~ok], v[~ok], "x", color="red", ms=5, label="rejected (constraints)")
        best = np.minimum.accumulate(np.where(ok, v, np.inf))
        ax.step(h["trial"], best, where="post", color="black", label="best so far")
        ax.set_xlabel("trial")
        ax.set_ylabel(f"{self.settings['objective']} settling [ms]")
        ax.legend(fontsize="small")
        return fig

    def __repr__(self) -> str:
        shown = ", ".join(f"{k}={v:.4g}" for k, v in self.best.items())
        return (
            f"TuningResult(best {shown}; training {self.settings['objective']} "
            f"{self.best_value * 1e3:.3g} ms over {len(self.history)} trials)"
        )
