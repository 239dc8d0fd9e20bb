"""`shootout`: friction compensators against each other on paired campaigns, on several plants.

Every compensator (a mapping name → controller) runs on every plant (a mapping name → friction
model), paired: on one plant every compensator sees the same steps, the same friction draws and
the same noise, because each plant's run is one :func:`~niasa.campaign` with all compensators.
The machinery — executors, Dask, checkpoints, progress, determinism — is the campaign's.

A compensator may bring its own move (``moves=``; e.g. :func:`shaped_reference`, a shaped
reference with its snap feedforward): it then runs in a campaign of its own with the same seed
(the same steps, draws and noise), and every time is reported from one common origin, the end
of the shoot-out's ``move`` (see :func:`shootout`).
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike

from niasa import _checks
from niasa._files import resolve
from niasa._plot import figure_and_axes
from niasa.campaigns.result import CampaignResult
from niasa.campaigns.run import campaign
from niasa.errors import CheckpointError, ParameterError
from niasa.frequency import crossover_hz
from niasa.friction import MODELS, FrictionModel
from niasa.metrics import DEFAULT_TOLERANCES, tolerance_label
from niasa.profiles import PointToPoint, point_to_point

if TYPE_CHECKING:
    import pandas as pd
    from matplotlib.figure import Figure

    from niasa.campaigns.pattern import StepPattern
    from niasa.control import Controller, Pid
    from niasa.stage import Stage
    from niasa.variation import FrictionSpec

__all__ = [
    "SHAPED",
    "SHAPING_PERIODS",
    "ShootoutResult",
    "crossover_hz",
    "rivals",
    "shaped_reference",
    "shootout",
]

_PLANT = "plant"

_OFFSETS = "time_offsets"
"""Settings key of the per-compensator time offsets [s] of a shoot-out with its own moves."""

SHAPED = "PID + shaped ref."
"""The shaped-reference baseline's row in :func:`rivals`: the base PID with its snap
feedforward on the move shaped by :func:`shaped_reference`."""

SHAPING_PERIODS: float = 1.0
"""Length of each shaping stage of :func:`shaped_reference`, in periods of the base PID's
crossover [1/f_c]: the jerk ramp ``a/j`` and the snap window ``w = 2 j/s`` each last
``SHAPING_PERIODS / f_c`` [s]. Each stage is a moving average of the acceleration (a ramp of
``a/j`` is a bang-bang acceleration averaged over ``a/j``), whose first spectral zero is then at
the crossover: the reference's content above what the loop follows is cut, the move lasts about
``2 SHAPING_PERIODS / f_c`` longer. A stated rule, not tuned to any result."""


def shaped_reference(
    stage: Stage, pid: Pid, move: PointToPoint, *, crossover: float | None = None
) -> tuple[Pid, PointToPoint]:
    """The shaped-reference baseline: ``pid`` with its snap feedforward, and ``move`` shaped.

    The move keeps ``move``'s distance, start, acceleration and velocity limits and gets a
    jerk limit ``j = a f_c / SHAPING_PERIODS`` [m/s³] (or ``move``'s own jerk limit where that is
    lower) and a snap limit ``s = 2 j f_c / SHAPING_PERIODS`` [m/s⁴], so that the acceleration
    ramps over ``SHAPING_PERIODS / f_c`` and the moving-average window is ``w = 2 j / s =
    SHAPING_PERIODS / f_c`` [s] (:data:`SHAPING_PERIODS`, :func:`niasa.profiles.point_to_point`),
    with ``f_c`` the base PID's crossover (:func:`crossover_hz`, or ``crossover`` [Hz]). The law
    is ``pid`` with ``ksff = −kaff T²/12`` [N·s⁴/m] (``T`` the sample period): the snap
    feedforward that cancels the interval acceleration feedforward's lead on a ramping
    acceleration (``Pid``; 0 for a PID without acceleration feedforward). Run it in
    :func:`shootout` with ``moves={name: move}``: the shaped move lasts longer, and the
    shoot-out reports its times from the end of the unshaped move.

    Returns
    -------
    tuple of Pid and PointToPoint
        The law and its move.
    """
    import dataclasses

    from niasa.control import Pid

    if not isinstance(pid, Pid):
        raise ParameterError(f"invalid pid = {pid!r}: must be a niasa.Pid", "pid")
    if not isinstance(move, PointToPoint) or move.snap is not None:
        raise ParameterError(
            f"invalid move = {move!r}: must be a PointToPoint without a snap limit", "move"
        )
    fc = crossover_hz(stage, pid) if crossover is None else float(crossover)
    if not (np.isfinite(fc) and fc > 0):
        raise ParameterError(f"invalid crossover = {fc} Hz: must be finite and > 0", "crossover")
    stage_time = SHAPING_PERIODS / fc
    jerk = move.accel / stage_time
    if move.jerk is not None:
        jerk = min(jerk, float(move.jerk))
    snap = 2.0 * jerk / stage_time
    shaped = point_to_point(move.distance, move.accel, move.vmax, jerk, move.start, snap=snap)
    # 0 − x, not −x: no −0.0 for a PID without acceleration feedforward (it is the same PID).
    law = dataclasses.replace(pid, ksff=0.0 - pid.kaff * stage.period**2 / 12.0)
    return law, shaped


class ShootoutResult:
    """The campaigns of a shoot-out, one per plant (:func:`shootout`).

    Attributes
    ----------
    results : dict of str to CampaignResult
        Per plant, its campaign (every compensator, paired).
    """

    def __init__(self, results: dict[str, CampaignResult]) -> None:
        if not results:
            raise ParameterError("invalid plants: at least one plant is needed", "plants")
        self.results = dict(results)

    @property
    def plants(self) -> list[str]:
        """Plant names, in order."""
        return list(self.results)

    @property
    def compensators(self) -> list[str]:
        """Compensator names, in order."""
        return next(iter(self.results.values())).controllers

    @property
    def offsets(self) -> dict[str, float]:
        """Per compensator, the time [s] from the end of the shoot-out's move to the end of its
        own (``shootout(moves=...)``; 0 on the shoot-out's move): what was added to its
        settling and entry times, all of which count from the end of the shoot-out's move."""
        first = next(iter(self.results.values()))
        given = first.settings.get(_OFFSETS, {})
        return {c: float(given.get(c, 0.0)) for c in self.compensators}

    @property
    def tolerances(self) -> np.ndarray:
        """Settling tolerances [m]."""
        return next(iter(self.results.values())).tolerances

    @property
    def steps(self) -> pd.DataFrame:
        """One row per step, plant and compensator (the campaigns' tables with a ``plant``
        column first)."""
        import pandas as pd

        frames = []
        for name, res in self.results.items():
            df = res.steps.copy()
            df.insert(0, _PLANT, name)
            frames.append(df)
        return pd.concat(frames, ignore_index=True)

    def summary(self) -> pd.DataFrame:
        """:meth:`table` (the results' shared vocabulary: ``summary()`` is a DataFrame)."""
        return self.table()

    def to_pandas(self) -> pd.DataFrame:
        """The per-step results of every plant in long form: each campaign's
        :meth:`CampaignResult.tidy` with a ``plant`` column first."""
        import pandas as pd

        frames = []
        for name, res in self.results.items():
            df = res.tidy()
            df.insert(0, _PLANT, name)
            frames.append(df)
        return pd.concat(frames, ignore_index=True)

    def table(self) -> pd.DataFrame:
        """Plant × compensator × tolerance: the censoring-aware statistics of
        :meth:`CampaignResult.summary` — restricted ``mean`` [s] with ``lower_bound``,
        ``std``, Kaplan–Meier ``median`` and ``p95`` [s] (``inf``: not reached within the
        record), ``n``, ``unsettled``, ``unsettled_share``, ``mean_settled`` [s] — then
        in-position noise [m rms] and peak error during the move [m]."""
        import pandas as pd

        frames = []
        for plant, res in self.results.items():
            s = res.summary().reset_index()
            peak = res.steps.groupby("controller")["peak_error"].mean()
            s["peak_error"] = s["controller"].map(peak)
            s.insert(0, _PLANT, plant)
            frames.append(s)
        out = pd.concat(frames, ignore_index=True).rename(columns={"controller": "compensator"})
        cols = [
            _PLANT,
            "compensator",
            "tolerance",
            "mean",
            "lower_bound",
            "std",
            "median",
            "p95",
            "n",
            "unsettled",
            "unsettled_share",
            "mean_settled",
            "in_position_noise",
            "peak_error",
        ]
        return out[cols].set_index([_PLANT, "compensator", "tolerance"])

    def at(self, tolerance: float | str) -> pd.DataFrame:
        """:meth:`table` at one tolerance (metres, within 1e-6 relative, or its label
        ``"3nm"``), indexed by plant and compensator."""
        first = next(iter(self.results.values()))
        label = tolerance_label(first.tolerances[first._tolerance_index(tolerance)])
        return self.table().xs(label, level="tolerance")

    def reduction(self, base: str = "PID", *, resamples: int = 2000) -> pd.DataFrame:
        """Reduction of the restricted mean settling time of every compensator against
        ``base`` [%], per plant and tolerance, paired over all steps (unsettled ones counted
        at the record), with paired bootstrap 95 % intervals (``ci_low``, ``ci_high``), the
        Wilcoxon ``p_value`` and the ``lower_bound`` / ``bound`` flags of
        :meth:`CampaignResult.reduction`."""
        import pandas as pd

        if base not in self.compensators:
            raise ParameterError(f"invalid base = {base!r}: one of {self.compensators}", "base")
        frames = []
        for plant, res in self.results.items():
            for other in self.compensators:
                if other == base:
                    continue
                r = res.reduction(base, other, resamples=resamples).reset_index()
                r.insert(0, "compensator", other)
                r.insert(0, _PLANT, plant)
                frames.append(r)
        return pd.concat(frames, ignore_index=True).set_index([_PLANT, "compensator", "tolerance"])

    def plot(
        self,
        tolerances: ArrayLike | None = None,
        *,
        title: str | None = None,
    ) -> Figure:
        """A ranked dot plot, one panel per plant, readable for ten laws: per compensator (a
        row, ranked by its restricted mean at the first tolerance) a dot at the restricted
        mean settling time [ms] per tolerance and a line over its Kaplan–Meier 5–95 % range;
        a hollow dot is a lower bound (some steps did not settle within the record; a
        percentile not reached is drawn at the record). Returns the figure.

        Parameters
        ----------
        tolerances : array_like, optional
            Tolerances [m] to show (each one the campaigns measured); default ±3, ±10, ±100 nm
            where measured, else all.
        title : str, optional
            The figure's title.
        """
        first = next(iter(self.results.values()))
        if tolerances is None:
            wanted = [t for t in (3e-9, 10e-9, 100e-9) if np.isclose(first.tolerances, t).any()]
            tolerances = wanted or list(first.tolerances)
        labels = [
            tolerance_label(first.tolerances[first._tolerance_index(float(t))])
            for t in np.atleast_1d(tolerances)
        ]
        n = len(self.results)
        rows = len(self.compensators)
        fig, axes = figure_and_axes(
            None, nrows=1, ncols=n, figsize=(4.6 * n, 1.0 + 0.42 * rows), squeeze=False
        )
        markers = ["o", "s", "D", "^", "v", "P"]
        for ax, (plant, res) in zip(axes[0], self.results.items(), strict=True):
            s = res.summary()
            top = (res.record or np.inf) * 1e3
            order = sorted(self.compensators, key=lambda c: s.loc[(c, labels[0]), "mean"])
            for k, tol in enumerate(labels):
                offset = (k - (len(labels) - 1) / 2) * 0.22
                for y, comp in enumerate(order):
                    row = s.loc[(comp, tol)]
                    mean = min(float(row["mean"]), top / 1e3) * 1e3
                    lo = min(float(row["p05"]), top / 1e3) * 1e3
                    hi = min(float(row["p95"]), top / 1e3) * 1e3
                    color = f"C{k}"
                    ax.plot([max(lo, 1e-3), max(hi, 1e-3)], [y + offset] * 2, color=color, lw=1)
                    ax.plot(
                        [max(mean, 1e-3)],
                        [y + offset],
                        markers[k % len(markers)],
                        color=color,
                        mfc="white" if bool(row["lower_bound"]) else color,
                        label=f"±{tol[:-2]} nm" if y == 0 else None,
                    )
            ax.set_yticks(range(rows), labels=order)
            ax.invert_yaxis()
            ax.set_xscale("log")
            ax.set_xlabel(
                "settling time after the end of the shoot-out's move [ms]"
                if any(self.offsets.values())
                else "settling time after the move [ms]"
            )
            ax.set_title(plant)
            ax.grid(True, which="both", axis="x", alpha=0.3)
        axes[0][-1].legend(
            fontsize="small", loc="upper left", bbox_to_anchor=(1.01, 1.0), title="mean, 5–95 %"
        )
        if title:
            fig.suptitle(title)
        return fig

    # -- storage ---------------------------------------------------------------------------

    def save(self, path: str | os.PathLike[str]) -> None:
        """Write every plant's steps and settings to one Parquet file (with a content digest,
        as :meth:`CampaignResult.save`); the suffix must be ``.parquet`` or ``.pq``."""
        first = next(iter(self.results.values()))
        settings = {
            "shootout": {
                p: {"settings": r.settings, "columns": list(r.steps.columns)}
                for p, r in self.results.items()
            }
        }
        CampaignResult(self.steps, first.tolerances, first.controllers, settings).save(path)

    @classmethod
    def load(cls, path: str | os.PathLike[str]) -> ShootoutResult:
        """Read a result written by :meth:`save` (the digest is checked)."""
        combined = CampaignResult.load(path)
        per = combined.settings.get("shootout")
        if not isinstance(per, dict) or _PLANT not in combined.steps.columns:
            raise ParameterError(f"invalid path = {os.fspath(path)!r}: not a shoot-out", "path")
        results = {}
        for plant, saved in per.items():
            df = combined.steps.loc[combined.steps[_PLANT] == plant, saved["columns"]]
            results[plant] = CampaignResult(
                df.reset_index(drop=True),
                combined.tolerances,
                combined.controllers,
                saved["settings"],
            )
        return cls(results)

    def _repr_html_(self) -> str:
        from niasa._display import html_table
        from niasa.campaigns.censored import format_summary

        t = self.table()
        text = format_summary(t).reset_index()
        rows = [
            [r.plant, r.compensator, f"±{r.tolerance[:-2]} nm", r.unsettled, r.mean, r.p95]
            for r in text.itertuples()
        ]
        return html_table(
            f"{self!r} (times in ms; unsettled steps censored at the record, ≥: a lower bound)",
            rows,
            ["plant", "compensator", "tolerance", "unsettled", "mean", "p95"],
        )

    def __repr__(self) -> str:
        return (
            f"ShootoutResult({len(self.compensators)} compensators × {len(self.plants)} plants: "
            f"{', '.join(self.plants)})"
        )


def rivals(
    stage: Stage, pid: Pid, move: PointToPoint
) -> tuple[dict[str, Controller], dict[str, PointToPoint]]:
    """The shoot-out's rows around base ``pid`` on ``stage``, declared once (``niasa shootout``
    and the report's section 13): every compensator at its default rule
    (:func:`niasa.compensators.defaults`) on ``move``, and :data:`SHAPED` right after the PID
    with its own move (:func:`shaped_reference`). Returns the laws and the moves that differ
    from ``move``, for :func:`shootout`'s ``moves``."""
    from niasa.compensators import defaults

    first, *rest = defaults(stage, pid).items()
    shaped, shaped_move = shaped_reference(stage, pid, move)
    return dict([first, (SHAPED, shaped), *rest]), {SHAPED: shaped_move}


def shootout(
    stage: Stage,
    compensators: Mapping[str, Controller],
    move: PointToPoint,
    plants: Mapping[str, FrictionModel],
    pattern: StepPattern | None = None,
    friction: FrictionSpec | None = None,
    tolerances: ArrayLike = DEFAULT_TOLERANCES,
    seed: int = 0,
    *,
    record: float = 1.0,
    in_position_tol: float = 3e-9,
    in_position_window: float = 0.5,
    moves: Mapping[str, PointToPoint] | None = None,
    executor: Any = None,
    workers: int | None = None,
    checkpoint: str | os.PathLike[str] | None = None,
    progress: bool | None = None,
) -> ShootoutResult:
    """Run every compensator on every plant, paired, as campaigns.

    Times count from one common origin, the end of ``move``. A compensator given a move of its
    own in ``moves`` (the same steps, made differently: e.g. :func:`shaped_reference`, which
    lasts longer) runs in a campaign of its own per plant with the same seed, pattern and
    friction — the same steps, friction draws and noise, paired with the others — whose record
    after its own move is shortened by its offset ``Δ = its move's duration − move.duration``
    [s], so that every compensator's record ends at the same instant (each step has the same
    length, so every step also starts at the same sample). Its settling and entry times are
    reported ``+ Δ``: from the end of ``move``, as everyone's; a move that ends later is not
    credited with its extra duration. An unsettled step stays unsettled (NaN) and is censored,
    like every other, at ``record`` after the end of ``move``
    (:attr:`ShootoutResult.offsets` holds each Δ).

    Parameters
    ----------
    stage : Stage
        The stage; each plant replaces its friction.
    compensators : mapping of str to controller
        The controllers compared (Pid, Niasa, FrictionFeedforward, DisturbanceObserver,
        ResetPid, VariableGainIntegral, Dither, …), by name.
    move : PointToPoint
        The move of every step.
    plants : mapping of str to friction model
        The plants' friction (any models of :data:`niasa.friction.MODELS`), by name.
    pattern, friction, tolerances, seed, record, in_position_tol, in_position_window
        As :func:`niasa.campaign` (the same seed on every plant: the same steps and noise);
        ``record`` [s] counts from the end of ``move``.
    moves : mapping of str to PointToPoint, optional
        Per compensator (a key of ``compensators``), its own move: the same distance and start
        as ``move`` and at least as long [s]; the others make ``move``.
    executor, workers, progress
        As :func:`niasa.campaign`.
    checkpoint : path, optional
        A checkpoint per plant: ``<stem>.<plant index><suffix>`` beside ``checkpoint``.

    Returns
    -------
    ShootoutResult
    """
    seed = _checks.seed(seed)  # once: a Generator must give every plant the same steps
    if not isinstance(plants, Mapping) or not plants:
        raise ParameterError("invalid plants: a non-empty mapping name → friction model", "plants")
    for name, model in plants.items():
        if not isinstance(model, MODELS):
            raise ParameterError(
                f"invalid plants[{name!r}] = {model!r}: must be a friction model", "plants"
            )
    names = _checks.names(plants, "plants")
    base = None
    if checkpoint is not None:
        base = resolve(checkpoint)
        if base.is_dir():
            raise CheckpointError(
                f"invalid checkpoint = {os.fspath(checkpoint)!r}: it is a directory; give a file "
                "path (one checkpoint per plant is written beside it)",
                os.fspath(checkpoint),
            )
    groups = _groups(compensators, move, moves, record, in_position_window)
    results = {}
    for k, (name, model) in enumerate(zip(names, plants.values(), strict=True)):
        parts = []
        for g, (own, offset, laws) in enumerate(groups):
            cp = None
            if base is not None:
                tag = f"{k}" if g == 0 else f"{k}-{g}"
                cp = base.with_name(f"{base.stem}.{tag}{base.suffix}")
            res = campaign(
                stage.replace(friction=model),
                {law: compensators[law] for law in laws},
                own,
                pattern,
                friction,
                tolerances,
                seed,
                record=record - offset,
                in_position_tol=in_position_tol,
                in_position_window=in_position_window,
                executor=executor,
                workers=workers,
                checkpoint=cp,
                progress=progress,
            )
            parts.append((res, offset))
        results[name] = _on_common_origin(parts, list(compensators), record)
    return ShootoutResult(results)


def _groups(
    compensators: Mapping[str, Controller],
    move: PointToPoint,
    moves: Mapping[str, PointToPoint] | None,
    record: float,
    in_position_window: float,
) -> list[tuple[PointToPoint, float, list[str]]]:
    """The campaigns of a shoot-out: per distinct move (``move`` first), the move, its time
    offset from the end of ``move`` [s] and its compensators, in the given order."""
    if not isinstance(compensators, Mapping) or not compensators:
        raise ParameterError(
            "invalid compensators: a non-empty mapping name → controller", "compensators"
        )
    if not isinstance(move, PointToPoint):
        raise ParameterError(f"invalid move = {move!r}: must be a PointToPoint", "move")
    own = {} if moves is None else moves
    if not isinstance(own, Mapping):
        raise ParameterError(
            f"invalid moves = {moves!r}: a mapping compensator name → PointToPoint", "moves"
        )
    groups: list[tuple[PointToPoint, float, list[str]]] = [(move, 0.0, [])]
    for name, m in own.items():
        if name not in compensators:
            raise ParameterError(
                f"invalid moves[{name!r}]: not a compensator ({list(compensators)})", "moves"
            )
        if not isinstance(m, PointToPoint):
            raise ParameterError(
                f"invalid moves[{name!r}] = {m!r}: must be a PointToPoint", "moves"
            )
        if m.distance != move.distance or m.start != move.start:
            raise ParameterError(
                f"invalid moves[{name!r}]: distance {m.distance} m from {m.start} m, but the "
                f"shoot-out's move goes {move.distance} m from {move.start} m (a compensator's "
                "own move must make the same steps)",
                "moves",
            )
        offset = float(m.duration) - float(move.duration)
        if offset < 0:
            raise ParameterError(
                f"invalid moves[{name!r}]: {m.duration:.6g} s, shorter than the shoot-out's "
                f"move ({move.duration:.6g} s), whose end is every time's origin; pass the "
                "shortest move as move",
                "moves",
            )
        if record - offset < in_position_window:
            raise ParameterError(
                f"invalid record = {record} s: moves[{name!r}] ends {offset:.6g} s after the "
                f"shoot-out's move, which leaves it {record - offset:.6g} s, less than the "
                f"in-position window ({in_position_window} s)",
                "record",
            )
    for name in compensators:
        m = own.get(name, move)
        at = next((g for g in groups if g[0] == m), None)
        if at is None:
            at = (m, float(m.duration) - float(move.duration), [])
            groups.append(at)
        at[2].append(name)
    return [g for g in groups if g[2]]


def _on_common_origin(
    parts: list[tuple[CampaignResult, float]], order: list[str], record: float
) -> CampaignResult:
    """One plant's campaigns (each with its time offset [s]) as one result with every time from
    the common origin: settling and entry times plus the offset, the common ``record`` [s],
    the compensators in ``order``; a single campaign on the shoot-out's move is returned as
    it is."""
    import pandas as pd

    if len(parts) == 1 and parts[0][1] == 0.0:
        return parts[0][0]
    first = parts[0][0]
    frames, offsets, controllers = {}, {}, {}
    for res, offset in parts:
        times = [c for c in res.steps.columns if c.startswith(("settling_", "entry_"))]
        for name in res.controllers:
            df = res.steps.iloc[res.rows_of(name)].copy()
            df[times] = df[times] + offset
            frames[name] = df
            offsets[name] = offset
            controllers[name] = res.settings["controllers"][name]
    steps = pd.concat([frames[n] for n in order], ignore_index=True)
    settings = {
        **first.settings,
        "controllers": {n: controllers[n] for n in order},
        "record": record,
        "moves": {n: res.settings["move"] for res, _ in parts for n in res.controllers},
        _OFFSETS: {n: offsets[n] for n in order},
    }
    return CampaignResult(steps, first.tolerances, order, settings)
