"""`campaign`: the paper's step experiments for several controllers, in parallel."""

from __future__ import annotations

import hashlib
import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike

from niasa import _checks, _core, _plausible
from niasa._args import floats, real
from niasa._core import __version__
from niasa._display import exact_repr
from niasa._parallel import derive_seed, generator, run_parallel
from niasa.campaigns.checkpoint import Checkpoint
from niasa.campaigns.pattern import StepPattern
from niasa.campaigns.result import CampaignResult
from niasa.control import Controller
from niasa.errors import ParameterError
from niasa.friction import Dahl, FrictionModel
from niasa.metrics import DEFAULT_TOLERANCES, tolerance_label
from niasa.profiles import PointToPoint
from niasa.stage import Stage
from niasa.variation import (
    DahlDistribution,
    FixedFriction,
    FrictionDistribution,
    FrictionMap,
    FrictionSequence,
    FrictionSpec,
)

if TYPE_CHECKING:
    import pandas as pd

__all__ = ["campaign"]


@dataclass(frozen=True)
class _ChainTask:
    """Everything one chain needs; plain data, so it pickles to any executor's workers."""

    name: str
    pass_index: int
    stage: Stage
    controller: Controller
    start: float
    targets: np.ndarray
    friction: list[FrictionModel | None]
    recorded: list[bool]
    move: PointToPoint
    record: float
    tolerances: np.ndarray
    in_position_tol: float
    in_position_window: float
    seed: int
    controller_precision: str


_BATCH = 8
"""Chains per executor task, all of one controller kind: niasa-core runs a batch's chains side
by side in lock-step in one thread (up to eight at once), on the AVX2 path whole samples of
four or eight lanes (two to eight chains) in vector registers where the plant and law have
that form, else their plant substeps in groups of four (bit-for-bit the results of one chain
at a time)."""


def _batches(todo: list[_ChainTask]) -> list[list[_ChainTask]]:
    """``todo`` in executor tasks of up to :data:`_BATCH` chains of one controller kind (the
    controllers in order of first appearance, each one's chains together): niasa-core runs a
    kind's chains in one lock-step group, so a batch that mixed kinds would split its lanes,
    and one batch per controller would leave lanes empty where a controller's chains are not a
    multiple of the group (a map's points of ten passes each)."""
    rank = {name: k for k, name in enumerate(dict.fromkeys(t.name for t in todo))}
    by_kind: dict[str, list[_ChainTask]] = {}
    for task in sorted(todo, key=lambda t: rank[t.name]):
        by_kind.setdefault(type(task.controller).kind, []).append(task)
    return [
        tasks[k : k + _BATCH] for tasks in by_kind.values() for k in range(0, len(tasks), _BATCH)
    ]


def _run_batch(batch: list[_ChainTask]) -> list[dict[str, np.ndarray]]:
    """Runs a batch of chains with the same stage and move in niasa-core (GIL released)."""
    first = batch[0]
    tols = np.require(first.tolerances, dtype=np.float64, requirements=["C_CONTIGUOUS", "ALIGNED"])
    out = _core.run_chains(
        first.stage,
        batch,
        first.move.accel,
        first.move.vmax,
        first.move.jerk,
        first.record,
        tols,
        first.in_position_tol,
        first.in_position_window,
        first.move.snap,
        first.controller_precision,
    )
    return [{k: np.asarray(v, dtype=np.float64) for k, v in d.items()} for d in out]


def _draw(
    stage: Stage, friction: FrictionSpec, seed: int, targets: np.ndarray
) -> tuple[list[list[FrictionModel | None]], dict[str, np.ndarray]]:
    """The true friction model of every step (passes × steps) and the table columns of what
    was drawn: ``sigma`` [N/m] and ``fc`` [N] on a Dahl stage (the drawn parameters
    themselves), ``stiffness_scale`` and ``force_scale`` [-] on a stage of another model (the
    spec's draws relative to its nominal, applied with the model's ``scaled``)."""
    shape = targets.shape
    nominal = stage.friction
    if nominal is None:
        if not (isinstance(friction, FixedFriction) and friction.dahl is None):
            raise ParameterError(
                "invalid friction: the stage is friction-free; pass FixedFriction() or a stage "
                "with friction",
                "friction",
            )
        nan = np.full(shape, np.nan)
        return [[None] * shape[1] for _ in range(shape[0])], {"sigma": nan, "fc": nan}
    rng = generator(seed, _DRAWS)
    if isinstance(nominal, Dahl):
        sigma, fc = friction.draw(rng, targets.ravel(), nominal)
        sigma = np.asarray(sigma, dtype=np.float64).reshape(shape)
        fc = np.asarray(fc, dtype=np.float64).reshape(shape)
        models: list[list[FrictionModel | None]] = [
            [Dahl(float(s), float(f), nominal.shape) for s, f in zip(rs, rf, strict=True)]
            for rs, rf in zip(sigma, fc, strict=True)
        ]
        return models, {"sigma": sigma, "fc": fc}
    ks, kf = friction.scales(rng, targets.ravel())
    ks = np.asarray(ks, dtype=np.float64).reshape(shape)
    kf = np.asarray(kf, dtype=np.float64).reshape(shape)
    models = [
        [nominal.scaled(float(a), float(b)) for a, b in zip(ra, rb, strict=True)]
        for ra, rb in zip(ks, kf, strict=True)
    ]
    return models, {"stiffness_scale": ks, "force_scale": kf}


_DRAWS, _NOISE = 0, 1
"""Streams under a campaign's seed: ``[seed, 0]`` draws the friction, ``[seed, 1, pass]`` seeds
pass ``pass``'s noise (the same for every controller: paired noise)."""


def _check_positive(name: str, value: float, unit: str) -> float:
    value = real(name, value, unit)
    if not (np.isfinite(value) and value > 0):
        raise ParameterError(f"invalid {name} = {value} {unit}: must be finite and > 0", name)
    return value


def _tolerances(tolerances: ArrayLike) -> np.ndarray:
    tols = floats("tolerances", tolerances, "m")
    if tols.size == 0:
        raise ParameterError(
            "invalid tolerances: at least one tolerance [m] is needed", "tolerances"
        )
    if not np.all(np.isfinite(tols) & (tols > 0)):
        raise ParameterError(
            f"invalid tolerances = {tols.tolist()} m: each must be finite and > 0", "tolerances"
        )
    _plausible.check_value("tolerances", tols.tolist(), "small_length")
    labels = [tolerance_label(t) for t in tols]
    dup = next((lab for lab in labels if labels.count(lab) > 1), None)
    if dup is not None:
        raise ParameterError(
            f"invalid tolerances = {tols.tolist()} m: {labels.count(dup)} of them are "
            f"±{dup} (the result's columns are named by tolerance); give each once",
            "tolerances",
        )
    return tols


def _controllers(controllers: Mapping[str, Controller]) -> dict[str, Controller]:
    if not isinstance(controllers, Mapping) or not controllers:
        raise ParameterError(
            "invalid controllers: need a non-empty mapping name -> controller",
            "controllers",
        )
    for name, ctrl in controllers.items():
        _checks.controller(ctrl, f"controllers[{name!r}]", "controllers")
    return dict(zip(_checks.names(controllers, "controllers"), controllers.values(), strict=True))


def campaign(
    stage: Stage,
    controllers: Mapping[str, Controller],
    move: PointToPoint,
    pattern: StepPattern | None = None,
    friction: FrictionSpec | Sequence[Dahl] | pd.DataFrame | None = None,
    tolerances: ArrayLike = DEFAULT_TOLERANCES,
    seed: int = 0,
    *,
    record: float = 1.0,
    in_position_tol: float = 3e-9,
    in_position_window: float = 0.5,
    warmup: bool = True,
    executor: Any = None,
    workers: int | None = None,
    checkpoint: str | os.PathLike[str] | None = None,
    progress: bool | None = None,
    controller_precision: str = "f64",
) -> CampaignResult:
    """Run a Monte-Carlo step campaign: every controller on the same steps, friction and noise.

    Each pass of the pattern is one chain: its steps run back to back in one servo loop, so the
    plant's state (position, friction, integrator, NIASA model) carries from one step to the
    next as on a real stage. Passes are independent chains and run in parallel; pass ``p``
    starts where ``p`` earlier passes would have left the stage. With ``warmup`` (default),
    each chain first makes one unrecorded step into its start position, in the direction of
    the pattern's last step, so that its first recorded step starts from the friction and
    integrator state a previous pass leaves rather than from a state of no force at all.

    Parameters
    ----------
    stage : Stage
        The stage (e.g. :meth:`niasa.Stage.als130h`).
    controllers : mapping of str to Pid or Niasa
        The controllers to compare, by name, e.g. ``{"PID": pid, "PID+NIASA": niasa}``.
    move : PointToPoint
        Every step's profile: ``abs(move.distance)`` [m], ``accel`` [m/s²], ``vmax`` [m/s],
        ``jerk`` [m/s³], ``snap`` [m/s⁴]; up steps go in the direction of ``move.distance``.
        ``move.start`` [m] is the pattern's origin.
    pattern : StepPattern, default StepPattern(5, 5, 25)
        Steps up and back per pass, and passes.
    friction : FrictionSpec, sequence of Dahl or DataFrame, optional
        How the true friction varies per step (FixedFriction, FrictionDistribution,
        DahlDistribution, FrictionMap or FrictionSequence of :mod:`niasa.variation`); default
        :class:`~niasa.variation.FrictionDistribution`: Table 2's *relative* spread around the
        stage's own model, whatever its family (absolute Table-2 numbers only by name,
        ``FrictionDistribution.paper()``). Drawn once per step from ``seed``, the same for
        every controller (paired). To replay given friction (a measured stage, another tool's
        campaign): a sequence of :class:`~niasa.Dahl` models, one per step in step order (pass
        by pass), or a DataFrame with columns ``sigma`` [N/m], ``fc`` [N] (or
        ``stiffness_scale``, ``force_scale`` [-] on a stage of another model), e.g. an earlier
        campaign's ``steps`` for one controller (:class:`~niasa.variation.FrictionSequence`).
    tolerances : array_like, default 3, 5, 10, 20, 50, 100 nm
        Settling tolerances [m].
    seed : int, default 0
        Seed of the friction draws and of every chain's noise; same seed, same result for any
        executor or number of workers.
    record : float, default 1.0
        Record after the end of each move [s] (the step's settling window).
    in_position_tol : float, default 3e-9
        Band whose settling starts the in-position window [m] (paper Table 3: 3 nm).
    in_position_window : float, default 0.5
        Length of the in-position window [s] (paper: 0.5 s); must fit in ``record``.
    warmup : bool, default True
        Start each chain with one unrecorded step (see above).
    executor : concurrent.futures.Executor or dask.distributed.Client, optional
        Where chains run; default a thread pool over all cores (the GIL is released in each
        simulation).
    workers : int, optional
        Threads of the default executor (default: all cores).
    checkpoint : path, optional
        A file where finished chains are appended; rerunning with the same settings resumes
        from it. A corrupt file or one written with other settings raises
        :class:`~niasa.errors.CheckpointError`.
    progress : bool, optional
        Show a tqdm progress bar; default: only on an interactive terminal.
    controller_precision : {"f64", "f32"}, default "f64"
        The precision every controller runs in, as in :func:`niasa.simulate`: ``"f32"`` runs
        niasa-control's f32 build of each law on integer encoder counts, as a drive would
        (laws without an f32 build, and stages without an encoder, are refused by name).

    Returns
    -------
    CampaignResult
    """
    _checks.stage(stage)
    ctrls = _controllers(controllers)
    for name, ctrl in ctrls.items():
        _checks.model_against_stage(stage, ctrl, f"controllers[{name!r}]")
    if not isinstance(move, PointToPoint) or move.distance == 0:
        raise ParameterError(
            "invalid move: must be a niasa.profiles.PointToPoint with a non-zero distance", "move"
        )
    pattern = StepPattern() if pattern is None else pattern
    if not isinstance(pattern, StepPattern):
        raise ParameterError(f"invalid pattern = {pattern!r}: must be a StepPattern", "pattern")
    if friction is None:
        friction = FrictionDistribution() if stage.friction is not None else FixedFriction()
    if not isinstance(
        friction, FixedFriction | FrictionDistribution | DahlDistribution | FrictionMap
    ):
        if isinstance(friction, str | bytes) or not (
            isinstance(friction, FrictionSequence)
            or hasattr(friction, "columns")
            or isinstance(friction, Sequence)
        ):
            raise ParameterError(
                f"invalid friction = {friction!r}: must be FixedFriction, FrictionDistribution, "
                "DahlDistribution, FrictionMap, FrictionSequence, a sequence of Dahl models (one "
                "per step) or a DataFrame of per-step parameters",
                "friction",
            )
        nominal = stage.friction
        friction = FrictionSequence.of(
            friction, nominal.shape if isinstance(nominal, Dahl) else None
        )
    tols = _tolerances(tolerances)
    record = _check_positive("record", record, "s")
    in_position_tol = _check_positive("in_position_tol", in_position_tol, "m")
    in_position_window = _check_positive("in_position_window", in_position_window, "s")
    if in_position_window > record:
        raise ParameterError(
            f"invalid record = {record} s: shorter than the in-position window "
            f"({in_position_window} s), which must fit after the move",
            "record",
        )
    seed = _checks.seed(seed)
    if controller_precision not in ("f64", "f32"):
        raise ParameterError(
            f"invalid controller_precision = {controller_precision!r}: must be 'f64' or 'f32'",
            "controller_precision",
        )

    # Geometry of every chain: warm-up start, then the pass's start and targets.
    d = float(move.distance)
    shift = (pattern.up - pattern.back) * d
    one_pass = pattern.positions(float(move.start), d)
    starts = one_pass[0] + shift * np.arange(pattern.passes)
    targets = starts[:, None] + (one_pass[1:] - one_pass[0])[None, :]
    warm_from = starts + (d if pattern.back > 0 else -d)
    everywhere = np.concatenate([targets.ravel(), starts, warm_from if warmup else starts])
    half = 0.5 * stage.travel
    if np.any(np.abs(everywhere) > half):
        raise ParameterError(
            f"invalid pattern: its positions span [{everywhere.min():.6g}, "
            f"{everywhere.max():.6g}] m, off the stage's travel [-{half:g}, {half:g}] m",
            "pattern",
        )

    models, drawn = _draw(stage, friction, seed, targets)
    tasks = []
    for p in range(pattern.passes):
        tg, fr, rec = targets[p], list(models[p]), [True] * pattern.steps_per_pass
        start = float(starts[p])
        if warmup:
            tg = np.concatenate([[starts[p]], tg])
            fr = [models[p][0], *fr]
            rec = [False, *rec]
            start = float(warm_from[p])
        for name, ctrl in ctrls.items():
            tasks.append(
                _ChainTask(
                    name,
                    p,
                    stage,
                    ctrl,
                    start,
                    np.ascontiguousarray(tg),
                    fr,
                    rec,
                    move,
                    record,
                    tols,
                    in_position_tol,
                    in_position_window,
                    derive_seed(seed, _NOISE, p),
                    controller_precision,
                )
            )

    settings = {
        "niasa_version": __version__,
        "stage": exact_repr(stage),
        "controllers": {k: exact_repr(v) for k, v in ctrls.items()},
        "move": repr(move),
        "pattern": repr(pattern),
        "friction": exact_repr(friction),
        "tolerances": tols.tolist(),
        "seed": seed,
        "record": record,
        "sample_period": stage.period,
        "in_position_tol": in_position_tol,
        "in_position_window": in_position_window,
        "warmup": warmup,
    }
    if controller_precision != "f64":  # f64 campaigns keep their settings (and checkpoints)
        settings["controller_precision"] = controller_precision
    done: dict[tuple[str, int], dict[str, np.ndarray]] = {}
    store = None
    if checkpoint is not None:
        fingerprint = hashlib.sha256(repr(sorted(settings.items())).encode()).hexdigest()
        store = Checkpoint(checkpoint, fingerprint)
        done = store.load()
    todo = [t for t in tasks if (t.name, t.pass_index) not in done]
    if todo:
        _execute(todo, done, store, executor, workers, progress, len(tasks))
    return CampaignResult._assemble(
        settings=settings,
        names=list(ctrls),
        pattern=pattern,
        tolerances=tols,
        starts=np.concatenate([starts[:, None], targets[:, :-1]], axis=1),
        targets=targets,
        drawn=drawn,
        chains=done,
    )


def _execute(
    todo: list[_ChainTask],
    done: dict[tuple[str, int], dict[str, np.ndarray]],
    store: Checkpoint | None,
    executor: Any,
    workers: int | None,
    progress: bool | None,
    total: int,
) -> None:
    """Runs ``todo`` in batches, recording each finished chain in ``done`` (and ``store``)."""

    def finished(batch: list[_ChainTask], results: list[dict[str, np.ndarray]]) -> None:
        for task, result in zip(batch, results, strict=True):
            done[(task.name, task.pass_index)] = result
            if store is not None:
                store.write((task.name, task.pass_index), result)

    run_parallel(
        _run_batch,
        _batches(todo),
        workers=workers,
        executor=executor,
        progress=progress,
        desc="campaign",
        unit="chain",
        size=len,
        total=total,
        on_result=finished,
    )
