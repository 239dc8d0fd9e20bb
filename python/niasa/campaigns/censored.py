"""Settling times as right-censored data: the statistics and comparisons of every campaign.

A step that has not settled by the end of its record has not "no settling time": its settling
time is longer than the record. Settling times are therefore right-censored at the record
[s], and every statistic here counts the unsettled steps:

- the **restricted mean** counts each unsettled step at the record, ``mean(min(T, record))``
  (the area under the Kaplan–Meier survival curve up to the record); where any step is
  unsettled it is a lower bound of the true mean (``lower_bound``);
- the **median and percentiles** are read off the Kaplan–Meier estimate: the smallest time by
  which that share of the steps has settled, ``inf`` (printed "> record") when the share is not
  reached within the record (every step is censored at the record, after every settling time,
  so the estimate is the share settled, i/n, in closed form; its curve and confidence band come
  from ``scipy.stats.ecdf`` on :class:`scipy.stats.CensoredData`);
- a **reduction** compares two arms paired over all steps (the same steps, friction and noise):
  the restricted means, a bootstrap that resamples step indices for both arms together, and a
  Wilcoxon signed-rank test on the restricted values (``scipy.stats.wilcoxon``).

:class:`~niasa.CampaignResult`, :class:`~niasa.ShootoutResult`, the command line and the
reproduction report all read settling statistics through this module.
"""

from __future__ import annotations

import math
import warnings
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from niasa.errors import ParameterError

__all__ = [
    "format_reduction",
    "format_summary",
    "format_time",
    "kaplan_meier",
    "km_quantile",
    "reduction",
    "restricted",
    "statistics",
]

_EPS = 1e-12
"""Slack on a Kaplan–Meier probability compared with a share (a share computed as a product of
ratios, as scipy does, can read 0.4999999999999999 for 5 of 10 steps)."""


def _times(times: ArrayLike, record: float) -> tuple[NDArray[np.float64], float]:
    t = np.asarray(times, dtype=np.float64).ravel()
    record = float(record)
    if not (math.isfinite(record) and record > 0):
        raise ParameterError(f"invalid record = {record} s: must be finite and > 0", "record")
    ok = np.isfinite(t)
    if np.any(t[ok] < 0) or np.any(t[ok] > record):
        raise ParameterError(
            f"invalid settling times: each must be in [0, record = {record:g}] s or NaN "
            "(not settled within the record)",
            "times",
        )
    return t, record


def restricted(times: ArrayLike, record: float) -> NDArray[np.float64]:
    """Settling times [s] with every unsettled step (NaN) counted at ``record`` [s]."""
    t, record = _times(times, record)
    return np.where(np.isfinite(t), t, record)


def _ecdf(t: NDArray[np.float64], record: float) -> Any:
    """scipy's Kaplan–Meier estimate of settled steps ``t`` (NaN: censored at ``record``);
    None when no step settled (the estimate is 0 up to the record)."""
    from scipy.stats import CensoredData, ecdf

    ok = np.isfinite(t)
    if not ok.any():
        return None
    return ecdf(CensoredData(uncensored=t[ok], right=np.full(int((~ok).sum()), record)))


def km_quantile(times: ArrayLike, record: float, share: float) -> float:
    """The Kaplan–Meier quantile [s]: the smallest time by which ``share`` (in (0, 1]) of the
    steps has settled; ``inf`` when that share is not reached within ``record`` [s], NaN for
    no steps."""
    t, record = _times(times, record)
    if not 0 < share <= 1:
        raise ParameterError(f"invalid share = {share}: must be in (0, 1]", "share")
    if t.size == 0:
        return math.nan
    # Every unsettled step is censored at the record, at or after every settled time: none
    # leaves the risk set before a settling time, so the Kaplan–Meier share settled at the
    # i-th settled time is exactly i/n (scipy.stats.ecdf's product of ratios, without
    # building it: tests/test_censoring.py checks the two agree).
    settled = np.sort(t[np.isfinite(t)])
    share_by = np.arange(1, settled.size + 1) / t.size
    i = int(np.searchsorted(share_by, share - _EPS, side="left"))
    return float(settled[i]) if i < settled.size else math.inf


def kaplan_meier(
    times: ArrayLike, record: float, *, confidence: float = 0.95
) -> dict[str, NDArray[np.float64]]:
    """The share of steps in position (settled) by time after the move, Kaplan–Meier.

    Returns
    -------
    dict
        ``time`` [s] (0, then every settling time observed, then ``record``), ``in_position``
        (share settled by then, [0, 1]), ``ci_low``, ``ci_high`` (pointwise ``confidence``
        band, scipy's log-log interval, which stays inside [0, 1]).
    """
    t, record = _times(times, record)
    if not 0 < confidence < 1:
        raise ParameterError(f"invalid confidence = {confidence}: must be in (0, 1)", "confidence")
    res = _ecdf(t, record) if t.size else None
    if res is None:
        zero = np.zeros(2)
        return {
            "time": np.array([0.0, record]),
            "in_position": zero,
            "ci_low": zero,
            "ci_high": zero,
        }
    q = res.cdf.quantiles
    keep = np.isin(q, t[np.isfinite(t)])  # the settling times, not the censoring time
    q, p = q[keep], res.cdf.probabilities[keep]
    with warnings.catch_warnings(), np.errstate(invalid="ignore", divide="ignore"):
        # scipy warns where the band is undefined (every step settled): handled below.
        warnings.simplefilter("ignore", RuntimeWarning)
        ci = res.cdf.confidence_interval(confidence, method="log-log")
    lo, hi = ci.low.probabilities[keep], ci.high.probabilities[keep]
    # Where every step has settled the log-log band degenerates (NaN): the estimate is exact.
    lo, hi = np.where(np.isfinite(lo), lo, p), np.where(np.isfinite(hi), hi, p)
    if q.size == 0 or q[0] > 0:  # the curve starts at 0 at the end of the move
        q, p, lo, hi = (np.concatenate([[0.0], a]) for a in (q, p, lo, hi))
    return {
        "time": np.append(q, record),
        "in_position": np.append(p, p[-1]),
        "ci_low": np.append(lo, lo[-1]),
        "ci_high": np.append(hi, hi[-1]),
    }


def statistics(times: ArrayLike, record: float | None) -> dict[str, Any]:
    """Censoring-aware settling statistics of one controller at one tolerance.

    ``times`` [s] are the steps' settling times, NaN where a step did not settle within
    ``record`` [s]. With ``record`` None (unknown), the statistics that need it (``mean``,
    ``std``) are NaN where a step is unsettled.

    Returns
    -------
    dict
        ``n``, ``settled``, ``unsettled``, ``unsettled_share`` [0, 1]; ``mean`` [s], the
        restricted mean (unsettled steps at the record), ``lower_bound`` (True where any step
        is unsettled, so the mean is a lower bound of the true one), ``std`` [s] of the
        restricted values; ``median``, ``p05``, ``p95`` [s], Kaplan–Meier (``inf``: not
        reached within the record); ``mean_settled`` [s], the mean over the settled steps only
        (biased low where steps are unsettled: a secondary reading).
    """
    t = np.asarray(times, dtype=np.float64).ravel()
    ok = np.isfinite(t)
    n, settled = int(t.size), int(ok.sum())
    out: dict[str, Any] = {
        "n": n,
        "settled": settled,
        "unsettled": n - settled,
        "unsettled_share": (n - settled) / n if n else math.nan,
        "lower_bound": settled < n,
    }
    nan = math.nan
    if n == 0:
        return {
            **out,
            **dict.fromkeys(("mean", "std", "median", "p05", "p95", "mean_settled"), nan),
        }
    if record is None and settled < n:  # the mean needs the record; the quantiles do not
        out["mean"] = out["std"] = nan
        # Any censoring time after the last settled step gives the same quantiles.
        record = float(np.nextafter(np.max(t[ok]), math.inf)) if settled else 1.0
    else:
        if record is None:
            record = max(float(np.max(t)), 1e-300)
        r = restricted(t, record)
        out["mean"] = float(np.mean(r))
        out["std"] = float(np.std(r, ddof=1)) if n > 1 else nan
    for key, share in (("median", 0.5), ("p05", 0.05), ("p95", 0.95)):
        out[key] = km_quantile(t, record, share)
    out["mean_settled"] = float(np.mean(t[ok])) if settled else nan
    return out


_BOUND = {
    (False, False): "exact",
    (True, False): "at least",
    (False, True): "at most",
    (True, True): "either way",
}
"""What the true reduction is against the one computed from restricted means, by (base has
unsettled steps, other has unsettled steps): a restricted mean is a lower bound of its arm's
true mean, so a censored base makes the reduction a lower bound ("at least"), a censored other
an upper bound ("at most"), both a bound either way."""


def reduction(
    base: ArrayLike,
    other: ArrayLike,
    record: float,
    *,
    resolution: float = 0.0,
    confidence: float = 0.95,
    resamples: int = 2000,
    seed: int = 0,
) -> dict[str, Any]:
    """Reduction of the settling time of ``other`` against ``base``, paired over all steps.

    ``base`` and ``other`` [s] are the settling times of the same steps (NaN: not settled
    within ``record`` [s]). ``reduction = 100 · (1 − mean_other / mean_base)`` [%] on the
    restricted means; ``ci_low``, ``ci_high`` from a percentile bootstrap that draws step
    indices ``resamples`` times (generator ``seed``) and uses the same indices for both arms
    (a resample whose base mean is below ``resolution`` has no ratio and is left out).
    Where the base mean is below ``resolution`` [s] (one sample period: a mean of steps that
    were inside the band when the move ended), the ratio measures nothing: the reduction is
    NaN and ``reason`` says why.

    Returns
    -------
    dict
        ``reduction``, ``ci_low``, ``ci_high`` [%]; ``mean_base``, ``mean_other`` [s]
        (restricted); ``reduction_median`` [%] on the Kaplan–Meier medians (NaN where either
        median is beyond the record or the base median is below ``resolution``);
        ``p_value`` of the two-sided Wilcoxon signed-rank test on the paired restricted values
        (NaN when every pair is equal); ``n`` paired steps, ``not_settled_base``,
        ``not_settled_other`` (unsettled counts);
        ``lower_bound`` (True where either arm has unsettled steps, so a mean is a lower
        bound); ``bound``: what the true reduction is against the value — ``"exact"``,
        ``"at least"`` (only the base has unsettled steps), ``"at most"`` (only the other
        has), ``"either way"`` (both); ``reason`` (empty, or why the reduction is NaN).
    """
    from scipy.stats import wilcoxon

    x, record = _times(base, record)
    y, _ = _times(other, record)
    if x.shape != y.shape:
        raise ParameterError(
            f"invalid other: {y.size} steps against the base's {x.size} (the arms are paired)",
            "other",
        )
    xr, yr = restricted(x, record), restricted(y, record)
    ux, uy = int(np.sum(~np.isfinite(x))), int(np.sum(~np.isfinite(y)))
    mb, mo = float(np.mean(xr)), float(np.mean(yr))
    out: dict[str, Any] = {
        "reduction": math.nan,
        "ci_low": math.nan,
        "ci_high": math.nan,
        "mean_base": mb,
        "mean_other": mo,
        "reduction_median": math.nan,
        "p_value": math.nan,
        "n": int(x.size),
        "not_settled_base": ux,
        "not_settled_other": uy,
        "lower_bound": bool(ux or uy),
        "bound": _BOUND[(ux > 0, uy > 0)],
        "reason": "",
    }
    floor = max(float(resolution), 0.0)
    if not mb > floor or not np.isfinite(mb):
        both = "both means are" if mo <= floor else "the base mean is"
        out["reason"] = (
            f"{both} below one sample period ({floor * 1e3:.3g} ms): no ratio to measure"
        )
        return out
    out["reduction"] = 100.0 * (1.0 - mo / mb)
    rng = np.random.default_rng(seed)
    idx = rng.integers(0, x.size, size=(int(resamples), x.size))
    boot_b, boot_o = xr[idx].mean(axis=1), yr[idx].mean(axis=1)
    fine = boot_b > floor
    boot = 100.0 * (1.0 - boot_o[fine] / boot_b[fine])
    if boot.size:
        lo, hi = np.percentile(boot, [50 * (1 - confidence), 50 * (1 + confidence)])
        out["ci_low"], out["ci_high"] = float(lo), float(hi)
    d = yr - xr
    if np.any(d != 0):
        out["p_value"] = float(wilcoxon(yr, xr).pvalue)
    med_b, med_o = km_quantile(x, record, 0.5), km_quantile(y, record, 0.5)
    if math.isfinite(med_b) and math.isfinite(med_o) and med_b > floor:
        out["reduction_median"] = 100.0 * (1.0 - med_o / med_b)
    return out


# -- printing -------------------------------------------------------------------------------

_SIGN = {"exact": "", "at least": "≥ ", "at most": "≤ ", "either way": "~"}


def format_time(seconds: float, *, bound: bool = False, digits: int = 0) -> str:
    """A settling statistic in ms: ``"> record"`` for ``inf`` (not reached within the record),
    ``"n/a"`` for NaN, ``"≥ 412"`` where ``bound`` (a lower bound)."""
    if seconds is None or (isinstance(seconds, float) and math.isnan(seconds)):
        return "n/a"
    if math.isinf(seconds):
        return "> record"
    return ("≥ " if bound else "") + f"{seconds * 1e3:.{digits}f}"


def format_reduction(row: Any, *, interval: bool = True, digits: int = 0) -> str:
    """A reduction row (of :func:`reduction` or ``CampaignResult.reduction``) as text:
    ``"≤ −74 [−90, −61]"`` (``≤``/``≥``: the true reduction is at most / at least this, as one
    arm has unsettled steps; ``~``: both arms do), or ``"n/a (reason)"``."""
    value = float(row["reduction"])
    if not math.isfinite(value):
        reason = str(row.get("reason", "") if hasattr(row, "get") else "")
        if not reason:
            return "n/a"
        return (
            "n/a (" + ("both means" if reason.startswith("both") else "base mean") + " < 1 sample)"
        )
    text = f"{_SIGN[str(row['bound'])]}{value:.{digits}f}"
    lo, hi = float(row["ci_low"]), float(row["ci_high"])
    if interval and math.isfinite(lo) and math.isfinite(hi):
        text += f" [{lo:.{digits}f}, {hi:.{digits}f}]"
    return text


def format_summary(summary: Any) -> Any:
    """A summary table (``CampaignResult.summary()`` or ``ShootoutResult.table()``) as text,
    times in ms: ``unsettled`` as ``"k/n"``, ``mean`` with ``≥`` where it is a lower bound,
    ``median``, ``p95`` ("> record" where not reached) and ``mean_settled``; the same index,
    tolerances as ``"±3 nm"``."""
    import pandas as pd

    def label(t: float | str) -> str:  # a tolerance [m] or its label ("3nm")
        value = float(t[:-2]) * 1e-9 if isinstance(t, str) else t
        return f"±{value * 1e9:g} nm"

    index = summary.index
    if isinstance(index, pd.MultiIndex) and "tolerance" in index.names:
        k = index.names.index("tolerance")
        index = index.set_levels([label(t) for t in index.levels[k]], level=k)
    elif index.name == "tolerance":
        index = pd.Index([label(t) for t in index], name="tolerance")
    return pd.DataFrame(
        {
            "unsettled": [
                f"{u}/{n}" for u, n in zip(summary["unsettled"], summary["n"], strict=True)
            ],
            "mean": [
                format_time(m, bound=bool(b))
                for m, b in zip(summary["mean"], summary["lower_bound"], strict=True)
            ],
            "median": [format_time(v) for v in summary["median"]],
            "p95": [format_time(v) for v in summary["p95"]],
            "mean_settled": [format_time(v) for v in summary["mean_settled"]],
        },
        index=index,
    )
