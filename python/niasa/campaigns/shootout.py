"""`shootout`: friction compensators against each other on paired campaigns, on several plants.

Every compensator (a mapping name → controller) runs on every plant (a mapping name → friction
model), paired: on one plant every compensator sees the same steps, the same friction draws and
the same noise, because each plant's run is one :func:`~niasa.campaign` with all compensators.
The machinery — executors, Dask, checkpoints, progress, determinism — is the campaign's.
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
from niasa.campaigns.result import CampaignResult, check_suffix
from niasa.campaigns.run import campaign
from niasa.errors import CheckpointError, ParameterError
from niasa.friction import MODELS, FrictionModel
from niasa.metrics import DEFAULT_TOLERANCES, tolerance_label

if TYPE_CHECKING:
    import pandas as pd
    from matplotlib.figure import Figure

    from niasa.campaigns.pattern import StepPattern
    from niasa.control import Controller
    from niasa.profiles import PointToPoint
    from niasa.stage import Stage
    from niasa.variation import FrictionSpec

__all__ = ["ShootoutResult", "shootout"]

_PLANT = "plant"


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
            ax.set_xlabel("settling time after the move [ms]")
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
        check_suffix(path, (".parquet", ".pq"), "Parquet")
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
    executor: Any = None,
    workers: int | None = None,
    checkpoint: str | os.PathLike[str] | None = None,
    progress: bool | None = None,
) -> ShootoutResult:
    """Run every compensator on every plant, paired, as campaigns.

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
        As :func:`niasa.campaign` (the same seed on every plant: the same steps and noise).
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
    results = {}
    for k, (name, model) in enumerate(zip(names, plants.values(), strict=True)):
        cp = None if base is None else base.with_name(f"{base.stem}.{k}{base.suffix}")
        results[name] = campaign(
            stage.replace(friction=model),
            compensators,
            move,
            pattern,
            friction,
            tolerances,
            seed,
            record=record,
            in_position_tol=in_position_tol,
            in_position_window=in_position_window,
            executor=executor,
            workers=workers,
            checkpoint=cp,
            progress=progress,
        )
    return ShootoutResult(results)
