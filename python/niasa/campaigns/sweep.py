"""`sweep`: one paired campaign per point of a parameter grid, read as a map with outcome classes.

Every point runs the same steps, friction draws and noise (one seed): the points of one stage go
into *one* :func:`niasa.campaign` (one controller per point, one pool, one checkpoint), so a map
is paired across its points as a campaign is across its controllers. The table holds, per point,
the censoring-aware statistics of :mod:`niasa.campaigns.censored` per tolerance and the outcome
class of :mod:`niasa.campaigns.outcome`.
"""

from __future__ import annotations

import contextlib
import itertools
import os
import warnings
from collections.abc import Callable, Mapping, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike

from niasa import _checks
from niasa._display import exact_repr
from niasa._plot import figure_and_axes
from niasa.campaigns import stored
from niasa.campaigns.outcome import OUTCOMES, UNSTABLE, classification_job, classify_step
from niasa.campaigns.pattern import StepPattern
from niasa.errors import DivergenceError, ModelWarning, ParameterError
from niasa.metrics import DEFAULT_TOLERANCES, tolerance_label

if TYPE_CHECKING:
    import pandas as pd
    from matplotlib.figure import Figure

__all__ = ["SweepResult", "grid_points", "sweep"]

_META_KEY = b"niasa.sweep"

Build = Callable[..., tuple[Any, Any]]


def grid_points(grid: Mapping[str, ArrayLike] | Sequence[Mapping[str, Any]]) -> list[dict]:
    """The points of ``grid``: the full product of a mapping of names to values (the first name
    varies slowest), or a list of points (mappings with the same names), as given."""
    if isinstance(grid, Mapping):
        if not grid:
            raise ParameterError("invalid grid: no parameter to sweep", "grid")
        names = [str(k) for k in grid]
        axes = []
        for k, v in grid.items():
            values = np.atleast_1d(np.asarray(v)).ravel().tolist()
            if not values:
                raise ParameterError(f"invalid grid[{k!r}]: no values", "grid")
            axes.append(values)
        return [dict(zip(names, combo, strict=True)) for combo in itertools.product(*axes)]
    points = [dict(p) for p in grid] if isinstance(grid, Sequence) else None
    if not points or any(not isinstance(p, dict) for p in points):
        raise ParameterError(
            "invalid grid: must be a mapping of names to values or a non-empty list of points",
            "grid",
        )
    if any(set(p) != set(points[0]) for p in points):
        raise ParameterError("invalid grid: every point must have the same names", "grid")
    return points


@contextlib.contextmanager
def exploring() -> Any:
    """Silences :class:`~niasa.errors.ModelWarning` (a model above the stage's): a map or a
    tuning goes beyond the identified model on purpose, and its table says what happens."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ModelWarning)
        yield


def _built(build: Build, point: dict) -> tuple[Any, Any]:
    out = build(**point)
    if not (isinstance(out, tuple) and len(out) == 2):
        raise ParameterError(
            f"invalid build: must return (stage, controller); at {point} it returned {out!r}",
            "build",
        )
    stage, ctrl = out
    _checks.stage(stage)
    _checks.controller(ctrl, "build(...)[1]", "build")
    return stage, ctrl


def run_points(
    built: list[tuple[Any, Any]],
    move: Any,
    campaign_args: dict[str, Any],
    checkpoint: str | os.PathLike[str] | None,
) -> list[Any]:
    """The campaign of every point (``None`` where the point diverged): the points of one stage
    in one :func:`niasa.campaign`, each as controller ``"p<index>"`` (its result is shared)."""
    from niasa.campaigns.run import campaign

    groups: dict[str, list[int]] = {}
    for i, (stage, _) in enumerate(built):
        groups.setdefault(exact_repr(stage), []).append(i)
    out: list[Any] = [None] * len(built)
    for g, members in enumerate(groups.values()):
        stage = built[members[0]][0]
        ctrls = {f"p{i}": built[i][1] for i in members}
        path = None
        if checkpoint is not None:
            path = os.fspath(checkpoint) + ("" if len(groups) == 1 else f".{g}")
        try:
            res = campaign(stage, ctrls, move, checkpoint=path, **campaign_args)
            for i in members:
                out[i] = res
        except DivergenceError:
            # One point diverged: run the group's points one by one to find which.
            args = {**campaign_args, "progress": False}
            for i in members:
                try:
                    out[i] = campaign(stage, {f"p{i}": built[i][1]}, move, **args)
                except DivergenceError:
                    out[i] = None
    return out


def sweep(
    build: Build,
    grid: Mapping[str, ArrayLike] | Sequence[Mapping[str, Any]],
    move: Any,
    pattern: Any = None,
    friction: Any = None,
    tolerances: ArrayLike = DEFAULT_TOLERANCES,
    seed: int = 0,
    *,
    record: float = 1.0,
    outcome_tolerance: float | None = None,
    in_position_window: float | None = None,
    executor: Any = None,
    workers: int | None = None,
    checkpoint: str | os.PathLike[str] | None = None,
    progress: bool | None = None,
) -> SweepResult:
    """A paired campaign at every point of ``grid``, with its statistics and outcome class.

    Parameters
    ----------
    build : callable
        ``build(**point) -> (stage, controller)``.
    grid : mapping of str to array_like, or list of mappings
        The full product of the named values, or the points themselves.
    move, pattern, friction, tolerances, seed, record, executor, workers, progress
        As :func:`niasa.campaign` (``tolerances`` [m], ``record`` [s]): the same draws and
        noise at every point.
    outcome_tolerance : float, optional
        Tolerance [m] of the outcome classes; default the smallest of ``tolerances``.
    in_position_window : float, optional
        The in-position window [s]; default 0.5 s, or ``record`` when that is shorter.
    checkpoint : path, optional
        Finished chains are appended there (``<path>.<k>`` for the k-th stage when the points
        have several); a rerun resumes.

    Returns
    -------
    SweepResult
    """
    points = grid_points(grid)
    built = [_built(build, p) for p in points]
    tols = np.atleast_1d(np.asarray(tolerances, dtype=np.float64))
    otol = float(np.min(tols)) if outcome_tolerance is None else float(outcome_tolerance)
    if not np.any(np.isclose(tols, otol, rtol=1e-9, atol=0)):
        raise ParameterError(
            f"invalid outcome_tolerance = {otol} m: must be one of the tolerances "
            f"{tols.tolist()} m",
            "outcome_tolerance",
        )
    window = min(0.5, float(record)) if in_position_window is None else in_position_window
    args = {
        "pattern": pattern,
        "friction": friction,
        "tolerances": tols,
        "seed": seed,
        "record": record,
        "in_position_window": window,
        "executor": executor,
        "workers": workers,
        "progress": progress,
    }
    with exploring():
        results = run_points(built, move, args, checkpoint)
        outcomes = classify_points(results, built, move, otol, executor, workers)
    steps = (StepPattern() if pattern is None else pattern).steps
    summaries: dict[int, dict[Any, dict[str, Any]]] = {}
    for r in results:
        if r is not None and id(r) not in summaries:
            summaries[id(r)] = r.summary().to_dict("index")
    rows = [
        point_row(
            None if res is None else summaries[id(res)], f"p{i}", tols, float(record), out, steps
        )
        for i, (res, out) in enumerate(zip(results, outcomes, strict=True))
    ]
    import pandas as pd

    names = list(points[0])
    table = pd.concat([pd.DataFrame(points).reset_index(drop=True), pd.DataFrame(rows)], axis=1)
    settings = {
        "names": names,
        "tolerances": tols.tolist(),
        "outcome_tolerance": otol,
        "seed": int(_checks.seed(seed)),
        "record": float(record),
        "move": repr(move),
        "pattern": repr(pattern),
        "friction": exact_repr(friction),
    }
    return SweepResult(table, settings)


def classify_points(
    results: list[Any],
    built: list[tuple[Any, Any]],
    move: Any,
    tolerance: float,
    executor: Any,
    workers: int | None,
) -> list[tuple[str, Any]]:
    """The outcome class and detector reading of every point (:mod:`niasa.campaigns.outcome`)
    at ``tolerance`` [m]: the first unsettled step of each point re-simulated, in parallel on
    the sweep's pool (``results[i]`` None: the point diverged)."""
    from niasa._parallel import run_parallel

    jobs = [
        None if res is None else classification_job(res, f"p{i}", stage, ctrl, move, tolerance)
        for i, (res, (stage, ctrl)) in enumerate(zip(results, built, strict=True))
    ]
    todo = [j for j, job in enumerate(jobs) if job is not None]
    read = run_parallel(classify_step, [jobs[j] for j in todo], workers=workers, executor=executor)
    out: list[tuple[str, Any]] = [
        ("diverged", None) if res is None else ("settled", None) for res in results
    ]
    for j, reading in zip(todo, read, strict=True):
        out[j] = reading
    return out


def point_row(
    summary: dict[Any, dict[str, Any]] | None,
    name: str,
    tols: np.ndarray,
    record: float,
    outcome: tuple[str, Any],
    steps: int,
) -> dict[str, Any]:
    """One row of a sweep's table: the statistics of controller ``name`` in its campaign's
    ``summary`` (:meth:`~niasa.CampaignResult.summary` as a dict by ``(controller,
    tolerance)``) per tolerance, its in-position noise and ``outcome`` (class, detector
    reading); ``summary`` None: diverged, all ``steps`` counted unsettled at the ``record``
    [s]."""
    row: dict[str, Any] = {}
    if summary is None:
        for tol in tols:
            lab = tolerance_label(tol)
            row.update({f"mean_{lab}": record, f"p95_{lab}": np.inf, f"unsettled_{lab}": steps})
        row.update(
            in_position_noise=np.nan,
            outcome="diverged",
            cycle_period=np.nan,
            cycle_amplitude=np.inf,
        )
        return row
    for tol in tols:
        lab = tolerance_label(tol)
        s = summary[(name, lab)]
        row[f"mean_{lab}"] = float(s["mean"])
        row[f"p95_{lab}"] = float(s["p95"])
        row[f"unsettled_{lab}"] = int(s["unsettled"])
    row["in_position_noise"] = float(summary[(name, tolerance_label(tols[0]))]["in_position_noise"])
    kind, reading = outcome
    row["outcome"] = kind
    row["cycle_period"] = np.nan if reading is None else reading.period
    row["cycle_amplitude"] = np.nan if reading is None else reading.amplitude
    return row


class SweepResult:
    """Results of :func:`niasa.sweep`.

    Attributes
    ----------
    table : pandas.DataFrame
        One row per point: its coordinates, then per tolerance ``mean_<tol>`` [s] (restricted
        mean, unsettled steps at the record), ``p95_<tol>`` [s] (Kaplan–Meier; inf: not reached
        in the record), ``unsettled_<tol>`` [steps]; ``in_position_noise`` [m rms];
        ``outcome`` (settled, slow, limit_cycle, diverged), ``cycle_period`` [s] and
        ``cycle_amplitude`` [m] read by the detector (NaN when settled).
    settings : dict
        What the sweep ran with (JSON-able); ``names`` are the coordinates.
    """

    def __init__(self, table: pd.DataFrame, settings: dict[str, Any]) -> None:
        self.table = table
        self.settings = settings

    @property
    def names(self) -> list[str]:
        """The grid's coordinate names."""
        return list(self.settings["names"])

    def stable(self) -> np.ndarray:
        """True per point whose outcome is settled or slow (inside the stability boundary)."""
        return ~self.table["outcome"].isin(sorted(UNSTABLE)).to_numpy()

    def grid(self, x: str, y: str, value: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``value`` on the ``x`` × ``y`` grid: ``(xs, ys, Z)`` with ``Z[j, i]`` at ``ys[j]``,
        ``xs[i]`` (NaN where no point). The other coordinates must be single-valued."""
        for n in (x, y):
            if n not in self.names:
                raise ParameterError(f"unknown coordinate {n!r}: the sweep has {self.names}", n)
        others = [n for n in self.names if n not in (x, y) and self.table[n].nunique() > 1]
        if others:
            raise ParameterError(
                f"invalid plot: coordinates {others} vary too; select one value of each first",
                "x",
            )
        col = self.table[value]
        vals = (
            col.map(OUTCOMES.index).to_numpy(dtype=float)
            if value == "outcome"
            else col.to_numpy(dtype=float)
        )
        xs = np.unique(self.table[x].to_numpy(dtype=float))
        ys = np.unique(self.table[y].to_numpy(dtype=float))
        z = np.full((ys.size, xs.size), np.nan)
        ix = np.searchsorted(xs, self.table[x].to_numpy(dtype=float))
        iy = np.searchsorted(ys, self.table[y].to_numpy(dtype=float))
        z[iy, ix] = vals
        return xs, ys, z

    def plot(self, x: str, y: str, value: str = "mean_3nm", *, ax: Any = None) -> Figure:
        """Heatmap of ``value`` over ``x`` × ``y`` with the stability boundary (between the
        settled/slow and the limit-cycle/diverged points) drawn, unstable points hatched."""
        fig, ax = figure_and_axes(ax)
        xs, ys, z = self.grid(x, y, value)
        _, _, unstable = self.grid(x, y, "outcome")
        bad = np.where(np.isfinite(unstable), unstable >= OUTCOMES.index("limit_cycle"), False)
        mesh = ax.pcolormesh(xs, ys, z, shading="nearest", cmap="viridis")
        fig.colorbar(mesh, ax=ax, label=value)
        if bad.any() and (~bad).any() and xs.size > 1 and ys.size > 1:
            ax.contour(xs, ys, bad.astype(float), levels=[0.5], colors="red", linewidths=2)
        jy, ix = np.nonzero(bad)
        ax.scatter(xs[ix], ys[jy], marker="x", color="red", s=18, label="limit cycle / diverged")
        ax.set_xlabel(x)
        ax.set_ylabel(y)
        if bad.any():
            ax.legend(fontsize="small", loc="best")
        return fig

    # -- storage ---------------------------------------------------------------------------

    def save(self, path: str | os.PathLike[str]) -> None:
        """Write the table and settings to a Parquet file (needs pyarrow) with a content
        digest, atomically."""
        stored.write(path, self.table, _META_KEY, {"settings": self.settings})

    @classmethod
    def load(cls, path: str | os.PathLike[str]) -> SweepResult:
        """Read a result written by :meth:`save`; a corrupt file raises
        :class:`~niasa.errors.ResultFileError`."""
        return stored.read(
            os.fspath(path),
            _META_KEY,
            "niasa sweep result",
            lambda frame, meta: cls(frame, meta["settings"]),
        )

    def __repr__(self) -> str:
        counts = self.table["outcome"].value_counts().to_dict()
        shown = ", ".join(f"{k}: {counts[k]}" for k in OUTCOMES if k in counts)
        return f"SweepResult({len(self.table)} points over {self.names}; {shown})"
