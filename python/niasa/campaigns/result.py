"""`CampaignResult`: the per-step table of a campaign and what is read from it."""

from __future__ import annotations

import os
from typing import TYPE_CHECKING, Any, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from niasa._plot import figure_and_axes, place_legend
from niasa.campaigns import stored
from niasa.errors import ParameterError, ResultFileError
from niasa.metrics import tolerance_label

if TYPE_CHECKING:
    import pandas as pd
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

    from niasa.campaigns.pattern import StepPattern

__all__ = ["CampaignResult"]

_META_KEY = b"niasa.campaign"


_SUMMARY_UNITS = {
    "n": "steps",
    "settled": "steps",
    "unsettled": "steps",
    "unsettled_share": "",
    "lower_bound": "",
    "mean": "s",
    "std": "s",
    "median": "s",
    "p05": "s",
    "p95": "s",
    "mean_settled": "s",
    "in_position_noise": "m",
}
"""SI unit of each column of :meth:`CampaignResult.summary` (in its ``attrs["units"]``)."""

_REDUCTION_UNITS = {
    "reduction": "%",
    "ci_low": "%",
    "ci_high": "%",
    "mean_base": "s",
    "mean_other": "s",
    "reduction_median": "%",
    "p_value": "",
    "n": "steps",
    "not_settled_base": "steps",
    "not_settled_other": "steps",
}
"""Unit of each column of :meth:`CampaignResult.reduction` (in its ``attrs["units"]``)."""


class CampaignResult:
    """Results of :func:`niasa.campaign`.

    Attributes
    ----------
    steps : pandas.DataFrame
        One row per controller and step: ``controller``, ``pass``, ``step``, ``start`` [m],
        ``target`` [m], drawn ``sigma`` [N/m] and ``fc`` [N], then per tolerance
        ``settling_<tol>`` [s] (NaN: not settled within the record), ``settled_<tol>`` (bool)
        and ``entry_<tol>`` [s] (first entry into the band after the move; NaN: never), and
        ``in_position_noise`` [m rms] (NaN when the window does not fit after settling to the
        in-position tolerance), ``overshoot`` [m], ``peak_error`` [m] (during the move).
    tolerances : ndarray
        Settling tolerances [m].
    controllers : list of str
        Controller names, in the order given.
    settings : dict
        Every setting the campaign ran with (JSON-able).
    """

    def __init__(
        self,
        steps: pd.DataFrame,
        tolerances: NDArray[np.float64],
        controllers: list[str],
        settings: dict[str, Any],
    ) -> None:
        self.steps = steps
        self.tolerances = np.asarray(tolerances, dtype=np.float64)
        self.controllers = list(controllers)
        self.settings = settings
        self._grouped: tuple[Any, dict[str, NDArray[np.intp]]] | None = None

    @classmethod
    def _assemble(
        cls,
        *,
        settings: dict[str, Any],
        names: list[str],
        pattern: StepPattern,
        tolerances: NDArray[np.float64],
        starts: NDArray[np.float64],
        targets: NDArray[np.float64],
        drawn: dict[str, NDArray[np.float64]],
        chains: dict[tuple[str, int], dict[str, NDArray[np.float64]]],
    ) -> CampaignResult:
        import pandas as pd

        per = pattern.steps_per_pass
        k = len(names)
        res = [chains[(name, p)] for name in names for p in range(pattern.passes)]
        settling = np.concatenate([r["settling"] for r in res]).reshape(-1, tolerances.size)
        entry = np.concatenate([r["entry"] for r in res]).reshape(-1, tolerances.size)
        # Controller by controller, each pass by pass (the table's row order).
        cols: dict[str, Any] = {
            "controller": np.repeat(np.array(names, dtype=object), pattern.steps),
            "pass": np.tile(np.repeat(np.arange(pattern.passes), per), k),
            "step": np.tile(np.arange(per), pattern.passes * k),
            "start": np.tile(starts.ravel(), k),
            "target": np.tile(targets.ravel(), k),
            **{key: np.tile(v.ravel(), k) for key, v in drawn.items()},
        }
        for j, tol in enumerate(tolerances):
            lab = tolerance_label(tol)
            cols[f"settling_{lab}"] = settling[:, j]
            cols[f"settled_{lab}"] = np.isfinite(settling[:, j])
            cols[f"entry_{lab}"] = entry[:, j]
        for key in ("in_position_noise", "overshoot", "peak_error"):
            cols[key] = np.concatenate([r[key] for r in res])
        steps = pd.DataFrame(cols)
        steps["controller"] = steps["controller"].astype(str)
        return cls(steps, tolerances, names, settings)

    # -- reading ---------------------------------------------------------------------------

    def _check(self, name: str) -> None:
        if name not in self.controllers:
            raise ParameterError(
                f"unknown controller {name!r}: the campaign ran {self.controllers}", "controller"
            )

    def rows_of(self, controller: str) -> NDArray[np.intp]:
        """Positions in :attr:`steps` of ``controller``'s rows, in step order (the table is
        grouped once and the grouping kept while :attr:`steps` is the same table)."""
        self._check(controller)
        if self._grouped is None or self._grouped[0] is not self.steps:
            groups = self.steps.groupby("controller", sort=False).indices
            self._grouped = (self.steps, {str(k): np.asarray(v) for k, v in groups.items()})
        return self._grouped[1].get(controller, np.zeros(0, dtype=np.intp))

    def settling(self, controller: str) -> NDArray[np.float64]:
        """Settling times [s] of ``controller``, steps × tolerances (NaN: not settled)."""
        cols = [f"settling_{tolerance_label(t)}" for t in self.tolerances]
        return self.steps.iloc[self.rows_of(controller)][cols].to_numpy(dtype=np.float64)

    @property
    def record(self) -> float | None:
        """The record after each move [s], where every unsettled step is censored (None when
        the settings do not say, e.g. a result built by hand)."""
        value = self.settings.get("record")
        return None if value is None else float(value)

    @property
    def sample_period(self) -> float:
        """The servo's sample period [s] (0 when the settings do not say): the resolution of
        a settling time, below which a reduction is not measured."""
        return float(self.settings.get("sample_period", 0.0))

    def summary(self) -> pd.DataFrame:
        """Censoring-aware settling statistics per controller and tolerance.

        A step that did not settle within the record is counted, not left out: its settling
        time is censored at the record (:mod:`niasa.campaigns.censored`).

        Indexed by controller and ``tolerance``, the exact label the steps' columns use
        (``"3nm"``; ``attrs["tolerances"]`` maps each label to metres, ``attrs["units"]``
        gives each column's unit; :meth:`at` takes a tolerance in metres). Columns: ``n``
        steps, ``settled``, ``unsettled`` (steps still outside the band at the end of the
        record), ``unsettled_share`` [0, 1];
        ``mean`` [s], the restricted mean (unsettled steps counted at the record) and
        ``lower_bound`` (True where any step is unsettled: the mean is then a lower bound of
        the true mean); ``std`` [s] of the restricted values; ``median``, ``p05``, ``p95`` [s]
        from the Kaplan–Meier estimate (``inf`` where that share of the steps has not settled
        within the record); ``mean_settled`` [s], the mean over the settled steps only
        (biased low where steps are unsettled; a secondary reading); ``in_position_noise``
        [m rms] (mean over steps with a full window).
        """
        import pandas as pd

        from niasa.campaigns.censored import statistics

        rows = []
        cols = [f"settling_{tolerance_label(t)}" for t in self.tolerances]
        every = self.steps[cols].to_numpy(dtype=np.float64)
        noise = self.steps["in_position_noise"].to_numpy(dtype=np.float64)
        for name in self.controllers:
            at = self.rows_of(name)
            ts, ip = every[at], noise[at]
            ip_mean = float(np.nanmean(ip)) if np.isfinite(ip).any() else np.nan
            for j, tol in enumerate(self.tolerances):
                rows.append(
                    {
                        "controller": name,
                        "tolerance": tolerance_label(tol),
                        **statistics(ts[:, j], self.record),
                        "in_position_noise": ip_mean,
                    }
                )
        out = pd.DataFrame(rows).set_index(["controller", "tolerance"])
        self._label(out, _SUMMARY_UNITS)
        out.attrs["note"] = (
            "unsettled steps are censored at the record: mean is the restricted mean (a lower "
            "bound where unsettled > 0), median and p95 are Kaplan–Meier (inf: not reached "
            "within the record); mean_settled averages only the settled steps"
        )
        return out

    def reduction(
        self,
        base: str,
        other: str,
        *,
        confidence: float = 0.95,
        resamples: int = 2000,
        seed: int = 0,
    ) -> pd.DataFrame:
        """Percent reduction of the settling time of ``other`` against ``base``, paired over
        all steps, unsettled ones included.

        ``reduction = 100 · (1 − mean_other / mean_base)`` per tolerance on the restricted
        means (each unsettled step counted at the record); ``ci_low``, ``ci_high`` from a
        paired percentile bootstrap (step indices drawn ``resamples`` times with generator
        ``seed``, the same indices for both controllers); ``p_value`` of a Wilcoxon
        signed-rank test on the paired restricted values. Where either controller has
        unsettled steps a mean is a lower bound (``lower_bound``), and ``bound`` says what
        the true reduction is against the value. Where the base mean is below one sample
        period the reduction is NaN and ``reason`` says why
        (:func:`niasa.campaigns.censored.reduction`).

        Returns
        -------
        pandas.DataFrame
            Indexed by ``tolerance`` (its label, ``"3nm"``; ``attrs["tolerances"]`` in
            metres), columns ``reduction``, ``ci_low``, ``ci_high`` [%],
            ``not_settled_base``, ``not_settled_other``, ``lower_bound``, ``bound``,
            ``mean_base``, ``mean_other`` [s], ``reduction_median`` [%] (Kaplan–Meier
            medians), ``p_value``, ``n``, ``reason``.
        """
        import pandas as pd

        from niasa._args import integer, real
        from niasa.campaigns.censored import reduction as paired

        if not 0 < real("confidence", confidence) < 1:
            raise ParameterError(
                f"invalid confidence = {confidence}: must be in (0, 1)", "confidence"
            )
        resamples = integer("resamples", resamples, 1, 100_000)
        seed = integer("seed", seed, 0)
        a, b = self.settling(base), self.settling(other)
        record = self._censoring(a, b)
        rows = []
        for j, tol in enumerate(self.tolerances):
            r = paired(
                a[:, j],
                b[:, j],
                record,
                resolution=self.sample_period,
                confidence=confidence,
                resamples=int(resamples),
                seed=int(seed),
            )
            rows.append({"tolerance": tolerance_label(tol), **r})
        out = pd.DataFrame(rows).set_index("tolerance")
        self._label(out, _REDUCTION_UNITS)
        return out

    def _label(self, table: pd.DataFrame, units: dict[str, str]) -> None:
        """Puts the tolerances [m] behind the labels and the columns' units into ``attrs``."""
        table.attrs["tolerances"] = {tolerance_label(t): float(t) for t in self.tolerances}
        table.attrs["units"] = {c: units[c] for c in table.columns if c in units}

    def at(self, tolerance: float | str) -> pd.DataFrame:
        """:meth:`summary` at one tolerance, one row per controller: ``tolerance`` in metres
        (any float within 1e-6 relative of a measured one: ``at(3 * nm)`` and ``at(3e-9)``
        alike) or as its label (``"3nm"``)."""
        label = tolerance_label(self.tolerances[self._tolerance_index(tolerance)])
        return self.summary().xs(label, level="tolerance")

    def to_pandas(self) -> pd.DataFrame:
        """The per-step results as a DataFrame: :meth:`tidy` (the results' shared vocabulary:
        ``to_pandas()`` is the data, ``summary()`` the statistics, ``plot()`` a figure)."""
        return self.tidy()

    def tidy(self) -> pd.DataFrame:
        """The per-step settling results in long form: one row per step, controller and
        tolerance, columns ``controller``, ``pass``, ``step``, ``tolerance`` (label),
        ``tolerance_m`` [m], ``settling`` [s] (NaN: not settled within the record),
        ``settled``, ``entry`` [s] — for seaborn, ``groupby`` or a database."""
        import pandas as pd

        frames = []
        for tol in self.tolerances:
            lab = tolerance_label(tol)
            frames.append(
                pd.DataFrame(
                    {
                        "controller": self.steps["controller"],
                        "pass": self.steps["pass"],
                        "step": self.steps["step"],
                        "tolerance": lab,
                        "tolerance_m": float(tol),
                        "settling": self.steps[f"settling_{lab}"],
                        "settled": self.steps[f"settled_{lab}"],
                        "entry": self.steps[f"entry_{lab}"],
                    }
                )
            )
        out = pd.concat(frames, ignore_index=True)
        out.attrs["units"] = {"tolerance_m": "m", "settling": "s", "entry": "s"}
        return out

    def _censoring(self, *settling: NDArray[np.float64]) -> float:
        """The censoring time [s]: the record, which a result without it must not need."""
        if self.record is not None:
            return self.record
        if all(np.isfinite(s).all() for s in settling):
            return max(float(np.max(s, initial=0.0)) for s in settling) or 1.0
        raise ParameterError(
            "invalid settings: the result does not say its record (settings['record'] [s]), "
            "where its unsettled steps are censored",
            "settings",
        )

    def survival(self, tolerance: float, *, confidence: float = 0.95) -> pd.DataFrame:
        """The share of steps in position by time after the move, per controller: the
        Kaplan–Meier estimate of the settling-time distribution at ``tolerance`` [m], with
        its pointwise ``confidence`` band; unsettled steps are censored at the record, so a
        curve that ends below 1 says how many steps never settled.

        Returns
        -------
        pandas.DataFrame
            Columns ``controller``, ``time`` [s] (0, every settling time observed, and the
            record), ``in_position`` [0, 1], ``ci_low``, ``ci_high``; ``attrs`` hold
            ``tolerance`` [m] and ``record`` [s].
        """
        import pandas as pd

        from niasa.campaigns.censored import kaplan_meier

        j = self._tolerance_index(tolerance)
        columns = {name: self.settling(name)[:, j] for name in self.controllers}
        record = self._censoring(*columns.values())
        frames = [
            pd.DataFrame({"controller": name, **kaplan_meier(t, record, confidence=confidence)})
            for name, t in columns.items()
        ]
        out = pd.concat(frames, ignore_index=True)
        out.attrs.update(tolerance=float(self.tolerances[j]), record=record)
        return out

    def _tolerance_index(self, tolerance: float | str) -> int:
        from niasa._args import real

        if isinstance(tolerance, str):
            labels = [tolerance_label(t) for t in self.tolerances]
            if tolerance in labels:
                return labels.index(tolerance)
            raise ParameterError(
                f"invalid tolerance = {tolerance!r}: the campaign measured {labels}", "tolerance"
            )
        tol = real("tolerance", tolerance, "m")
        hit = np.flatnonzero(np.isclose(self.tolerances, tol, rtol=1e-6, atol=0.0))
        if hit.size == 0:
            raise ParameterError(
                f"invalid tolerance = {tol:g} m: the campaign measured "
                f"{[tolerance_label(t) for t in self.tolerances]}",
                "tolerance",
            )
        return int(hit[0])

    # -- plotting --------------------------------------------------------------------------

    def plot(
        self,
        ax: Axes | None = None,
        label: str | None = None,
        *,
        title: str | None = None,
        center: Literal["mean", "median"] = "mean",
        band: bool = True,
        logy: bool = False,
        legend: Literal["right", "best"] | None = "right",
        **kwargs: Any,
    ) -> Figure:
        """Settling time against tolerance per controller, with the spread of the steps
        (paper Figs. 10, 15–17); returns the figure.

        Each controller's ``center`` line (markers hollow where some steps did not settle in
        the record: the restricted mean is then a lower bound) over a shaded band from the
        5th to the 95th Kaplan–Meier percentile (``p05``, ``p95`` of :meth:`summary`, which
        count the unsettled steps; a percentile not reached within the record is drawn at the
        record): a spread that cannot fall below zero, unlike mean ± std of a skewed
        distribution. The tolerance axis is logarithmic, ticked at the campaign's tolerances.

        Parameters
        ----------
        ax : matplotlib Axes, optional
            Axes to draw on; a new figure otherwise.
        title : str, optional
            Axes title; by default "Mean settling time vs tolerance" (or "Median …").
        center : {"mean", "median"}, default "mean"
            The line drawn: the restricted mean is the paper's statistic and the one the
            reduction compares; the median stays inside the band for any skew (a median not
            reached within the record is drawn at the record).
        band : bool, default True
            Shade the 5–95 % range.
        logy : bool, default False
            Logarithmic settling-time axis (for controllers an order of magnitude apart).
        legend : {"right", "best"} or None, default "right"
            ``"right"``: outside the axes, so that no curve or band is hidden; ``"best"``:
            matplotlib's choice inside the axes; None: none.
        label : str, optional
            Prefix of every legend entry (``"<label> PID, mean"``), to tell two campaigns
            drawn on one axes apart.
        **kwargs
            Passed to matplotlib's ``plot`` for the centre lines (e.g. ``ls="--"``).

        Returns
        -------
        matplotlib Figure
        """
        from matplotlib.ticker import NullLocator

        if center not in ("mean", "median"):
            raise ParameterError(
                f"invalid center = {center!r}: must be 'mean' or 'median'", "center"
            )
        fig, ax = figure_and_axes(ax, figsize=(7.6, 4.2))
        s = self.summary()
        tol_nm = self.tolerances * 1e9
        top = self.record if self.record is not None else np.inf

        def ms(values: Any) -> NDArray[np.float64]:
            return np.minimum(np.asarray(values, dtype=np.float64), top) * 1e3

        for k, cname in enumerate(self.controllers):
            rows = s.loc[cname]
            name = f"{label} {cname}" if label else cname
            style = {"color": f"C{k}", "marker": "o", "ls": "-", **kwargs}
            color = style["color"]
            y = ms(rows[center])
            censored = rows["lower_bound"].to_numpy(dtype=bool)
            ax.plot(tol_nm, y, label=f"{name}, {center}", **style)
            if censored.any():
                ax.plot(
                    tol_nm[censored],
                    y[censored],
                    "o",
                    mfc="white",
                    color=color,
                    label=f"{name}: some steps not settled",
                )
            if band:
                ax.fill_between(
                    tol_nm,
                    ms(rows["p05"]),
                    ms(rows["p95"]),
                    color=color,
                    alpha=0.2,
                    lw=0,
                    label=f"{name}, 5–95 % of steps",
                )
        ax.set_xscale("log")
        ax.set_xticks(tol_nm, labels=[f"{t:g}" for t in tol_nm])
        ax.xaxis.set_minor_locator(NullLocator())
        if logy:
            ax.set_yscale("log")
        else:
            ax.set_ylim(bottom=0.0)
        ax.set_xlabel("settling tolerance [± nm]")
        ax.set_ylabel("settling time [ms]")
        ax.set_title(title or f"{center.capitalize()} settling time vs tolerance")
        ax.grid(True, which="both", alpha=0.3)
        place_legend(ax, legend)
        return fig

    def plot_survival(
        self,
        tolerances: ArrayLike | None = None,
        ax: Axes | None = None,
        *,
        share: float = 0.95,
        confidence: float = 0.95,
        band: bool = True,
        legend: Literal["right", "best"] | None = "right",
    ) -> Figure:
        """The settling distribution as an engineer reads it: the share of moves in position
        (settled to the band) against time after the move, per controller and tolerance
        (Kaplan–Meier, :meth:`survival`, with its ``confidence`` band). Each legend entry
        reads the time by which ``share`` of the moves is in position ("95 % after 412 ms",
        or "> record" where that share is not reached); a curve that ends below 100 % says
        how many moves never settled within the record.

        Parameters
        ----------
        tolerances : array_like, optional
            Tolerances [m] to draw (each one the campaign measured); default all.
        ax : matplotlib Axes, optional
            Axes to draw on; a new figure otherwise.
        share : float, default 0.95
            The share read off in the legend, drawn as a dotted line, in (0, 1].
        confidence : float, default 0.95
            Level of the shaded pointwise band.
        band : bool, default True
            Shade the band.
        legend : {"right", "best"} or None, default "right"
            As :meth:`plot`.

        Returns
        -------
        matplotlib Figure
        """
        from niasa.campaigns.censored import format_time, km_quantile

        if not 0 < share <= 1:
            raise ParameterError(f"invalid share = {share}: must be in (0, 1]", "share")
        tols = self.tolerances if tolerances is None else np.atleast_1d(tolerances)
        index = [self._tolerance_index(float(t)) for t in tols]
        fig, ax = figure_and_axes(ax, figsize=(7.6, 4.2))
        styles = ["-", "--", ":", "-.", (0, (5, 1)), (0, (3, 1, 1, 1))]
        for m, j in enumerate(index):
            curves = self.survival(float(self.tolerances[j]), confidence=confidence)
            record = curves.attrs["record"]
            for k, cname in enumerate(self.controllers):
                c = curves[curves["controller"] == cname]
                t = km_quantile(self.settling(cname)[:, j], record, share)
                reading = format_time(t, digits=0)
                reading += "" if reading == "> record" else " ms"
                ax.step(
                    c["time"] * 1e3,
                    c["in_position"] * 100,
                    where="post",
                    color=f"C{k}",
                    ls=styles[m % len(styles)],
                    label=f"{cname} ±{self.tolerances[j] * 1e9:g} nm: {share * 100:g} % "
                    f"after {reading}",
                )
                if band:
                    ax.fill_between(
                        c["time"] * 1e3,
                        c["ci_low"] * 100,
                        c["ci_high"] * 100,
                        step="post",
                        color=f"C{k}",
                        alpha=0.12,
                        lw=0,
                    )
        ax.axhline(share * 100, color="0.4", ls=":", lw=0.8)
        ax.set_ylim(0, 101)
        ax.set_xlim(left=0)
        ax.set_xlabel("time after the move [ms]")
        ax.set_ylabel("moves in position [%]")
        ax.set_title("Share of moves in position by time after the move (Kaplan–Meier)")
        ax.grid(True, alpha=0.3)
        place_legend(ax, legend)
        return fig

    # -- storage ---------------------------------------------------------------------------

    def save(self, path: str | os.PathLike[str]) -> None:
        """Write the per-step table and settings to a Parquet file (needs pyarrow), atomically:
        the file is replaced only when the new one is whole (a failed write leaves it as it was).

        Raises
        ------
        ParameterError
            ``path`` has a suffix other than ``.parquet``/``.pq`` (a ``.csv`` is not written).
        """
        meta = {
            "tolerances": self.tolerances.tolist(),
            "controllers": self.controllers,
            "settings": self.settings,
        }
        stored.write(path, self.steps, _META_KEY, meta)

    @classmethod
    def load(cls, path: str | os.PathLike[str]) -> CampaignResult:
        """Read a result written by :meth:`save`.

        ``path`` is the file, or a directory holding exactly one result. The content digest
        saved with the result is checked: a corrupt file raises
        :class:`~niasa.errors.ResultFileError` rather than returning changed values.
        """
        name = os.fspath(path)
        if os.path.isdir(name):
            paths = (os.path.join(name, f) for f in sorted(os.listdir(name)))
            found = [f for f in paths if os.path.isfile(f) and stored.holds(f, _META_KEY)]
            if len(found) != 1:
                raise ResultFileError(
                    f"{name} is a directory holding {len(found)} niasa campaign results "
                    f"{[os.path.basename(f) for f in found]}; pass one file",
                    name,
                )
            name = found[0]
        return stored.read(
            name,
            _META_KEY,
            "niasa campaign result",
            lambda steps, meta: cls(
                steps, np.asarray(meta["tolerances"]), meta["controllers"], meta["settings"]
            ),
        )

    def _repr_html_(self) -> str:
        from niasa._display import eng, html_table
        from niasa.campaigns.censored import format_summary

        s = self.summary()
        text = format_summary(s).reset_index()
        rows = [
            [
                r.controller,
                r.tolerance,
                r.unsettled,
                r.mean,
                r.median,
                r.p95,
                r.mean_settled,
                eng(ip, "m"),
            ]
            for r, ip in zip(text.itertuples(), s["in_position_noise"], strict=True)
        ]
        return html_table(
            f"CampaignResult: {len(self.steps)} steps (times in ms; unsettled steps censored "
            "at the record, ≥: a lower bound)",
            rows,
            [
                "controller",
                "tolerance",
                "unsettled",
                "mean",
                "median",
                "p95",
                "mean of settled",
                "in-position rms",
            ],
        )

    def __repr__(self) -> str:
        return (
            f"CampaignResult({len(self.steps)} steps, controllers={self.controllers}, "
            f"tolerances={[tolerance_label(t) for t in self.tolerances]})"
        )
