"""Settling times are right-censored at the record: statistics and comparisons count every step
(`niasa.campaigns.censored`, `CampaignResult.summary`, `.reduction`, `.survival`)."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest
from niasa.campaigns import CampaignResult
from niasa.campaigns.censored import (
    format_reduction,
    kaplan_meier,
    km_quantile,
    reduction,
    statistics,
)
from niasa.errors import ParameterError
from niasa.metrics import tolerance_label

RECORD = 1.0
PERIOD = 1 / 8000

# Six steps, two never settle within the 1 s record. By hand: the Kaplan–Meier share settled
# steps up by 1/6 at 0.1, 0.2, 0.3, 0.5 s and stays at 4/6 (two censored at the record);
# median = 0.3 s (first time the share reaches 1/2), p95 not reached; restricted mean
# = (0.1 + 0.2 + 0.3 + 0.5 + 1 + 1)/6 = 3.1/6 s; the settled-only mean 1.1/4 = 0.275 s.
SMALL = [0.1, math.nan, 0.3, 0.2, math.nan, 0.5]


def test_kaplan_meier_median_and_restricted_mean_by_hand() -> None:
    """Fails if unsettled steps are dropped from the statistics (median 0.25, mean 0.275), if
    the median interpolates or is read from the settled steps only, or if a percentile not
    reached within the record reads as a number."""
    s = statistics(SMALL, RECORD)
    assert (s["n"], s["settled"], s["unsettled"]) == (6, 4, 2)
    assert s["unsettled_share"] == pytest.approx(2 / 6)
    assert s["mean"] == pytest.approx(3.1 / 6)
    assert s["lower_bound"] is True
    assert s["median"] == pytest.approx(0.3)
    assert s["p05"] == pytest.approx(0.1)
    assert s["p95"] == math.inf
    assert s["mean_settled"] == pytest.approx(0.275)
    km = kaplan_meier(SMALL, RECORD)
    np.testing.assert_allclose(km["time"], [0.0, 0.1, 0.2, 0.3, 0.5, 1.0])
    np.testing.assert_allclose(km["in_position"], [0, 1 / 6, 2 / 6, 3 / 6, 4 / 6, 4 / 6])
    assert np.all(km["ci_low"] <= km["in_position"]) and np.all(km["in_position"] <= km["ci_high"])
    # The restricted mean is the area above the Kaplan–Meier share settled, up to the record.
    area = np.sum(np.diff(km["time"]) * (1 - km["in_position"][:-1]))
    assert area == pytest.approx(s["mean"])


def test_median_on_an_exact_half_and_all_or_none_settled() -> None:
    """Fails if a share of exactly 1/2 reads as not reached (the estimate is a product of
    ratios), or if a campaign with no settled step gives a finite median or a NaN mean."""
    assert km_quantile([0.1, 0.2, math.nan, math.nan], RECORD, 0.5) == pytest.approx(0.2)
    none = statistics([math.nan] * 3, RECORD)
    assert none["mean"] == RECORD and none["median"] == math.inf and none["lower_bound"]
    allzero = statistics([0.0] * 3, RECORD)
    assert allzero["mean"] == 0.0 and allzero["median"] == 0.0 and not allzero["lower_bound"]


def _campaign(base: np.ndarray, other: np.ndarray, record: float = RECORD) -> CampaignResult:
    tol = 3e-9
    frames = []
    for name, t in (("PID", base), ("law", other)):
        frames.append(
            pd.DataFrame(
                {
                    "controller": name,
                    f"settling_{tolerance_label(tol)}": t,
                    "in_position_noise": np.full(t.size, 1e-9),
                }
            )
        )
    steps = pd.concat(frames, ignore_index=True)
    return CampaignResult(
        steps, np.array([tol]), ["PID", "law"], {"record": record, "sample_period": PERIOD}
    )


def test_a_law_that_never_settles_cannot_read_as_pid() -> None:
    """46 of 50 steps of a law never settle, the 4 that do settle fast. Fails if the reduction
    averages only the settled steps (it would read +85 %), if it is not flagged as a bound
    (an upper one: the law's true mean is longer still), or if its interval or test miss it."""
    rng = np.random.default_rng(1)
    base = rng.uniform(0.2, 0.4, 50)
    law = np.full(50, np.nan)
    law[:4] = 0.05
    res = _campaign(base, law)
    s = res.summary()
    assert s.loc[("law", "3nm"), "unsettled"] == 46
    assert s.loc[("law", "3nm"), "mean"] == pytest.approx((4 * 0.05 + 46 * RECORD) / 50)
    assert s.loc[("law", "3nm"), "mean_settled"] == pytest.approx(0.05)
    r = res.reduction("PID", "law", resamples=500).loc["3nm"]
    assert r["reduction"] < -150
    assert r["lower_bound"] and r["bound"] == "at most"
    assert r["ci_high"] < 0
    assert r["p_value"] < 1e-6
    assert r["not_settled_base"] == 0 and r["not_settled_other"] == 46
    assert format_reduction(r).startswith("≤ -")


def test_the_bootstrap_stays_paired_with_unsettled_steps_in_one_arm() -> None:
    """The other arm's restricted value is exactly twice the base's on every step: where it
    settles (base below 0.5 s) and where it never does (base exactly 0.5 s, the other censored
    at the 1 s record). Every paired resample then gives −100 % exactly. Fails if the arms are
    resampled with different indices, or if unsettled steps are left out of either arm."""
    rng = np.random.default_rng(2)
    base = rng.uniform(0.05, 0.45, 40)
    base[::4] = 0.5
    other = 2 * base
    other[::4] = np.nan  # 10 of 40 never settle
    r = reduction(base, other, RECORD, resamples=1000, seed=3)
    assert r["reduction"] == pytest.approx(-100.0)
    assert r["ci_low"] == pytest.approx(-100.0, abs=1e-9)
    assert r["ci_high"] == pytest.approx(-100.0, abs=1e-9)


def test_reduction_between_means_below_a_sample_period_is_not_a_percentage() -> None:
    """Both arms are inside the band when the move ends (means of 0.05 and 0 ms): fails if
    that reads as a 100 % reduction rather than NaN with the reason."""
    base = np.zeros(20)
    base[0] = 1e-3  # one step settles 1 ms late: mean 0.05 ms, below one 0.125 ms period
    r = _campaign(base, np.zeros(20)).reduction("PID", "law", resamples=100).loc["3nm"]
    assert math.isnan(r["reduction"]) and "sample period" in r["reason"]
    assert format_reduction(r).startswith("n/a")


def test_survival_reads_off_the_share_in_position() -> None:
    """Fails if the survival curve leaves the unsettled steps out (it would reach 100 %) or
    puts the campaign's p95 anywhere but the first time it reaches 95 %."""
    base = np.linspace(0.01, 0.5, 20)
    other = base.copy()
    other[:5] = np.nan
    res = _campaign(base, other)
    sv = res.survival(3e-9)
    pid = sv[sv.controller == "PID"]
    law = sv[sv.controller == "law"]
    assert pid["in_position"].iloc[-1] == pytest.approx(1.0)
    assert law["in_position"].iloc[-1] == pytest.approx(15 / 20)
    p95 = res.summary().loc[("PID", "3nm"), "p95"]
    assert pid.loc[pid["in_position"] >= 0.95 - 1e-12, "time"].iloc[0] == pytest.approx(p95)
    assert res.summary().loc[("law", "3nm"), "p95"] == math.inf
    with pytest.raises(ParameterError, match="tolerance"):
        res.survival(5e-9)


def test_plot_survival_labels_the_reading() -> None:
    pytest.importorskip("matplotlib")
    import matplotlib

    matplotlib.use("Agg")
    base = np.linspace(0.01, 0.5, 20)
    other = base.copy()
    other[:5] = np.nan
    ax = _campaign(base, other).plot_survival(share=0.95).axes[0]  # 19 of 20 settled by 474 ms
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert "PID ±3 nm: 95 % after 474 ms" in labels
    assert "law ±3 nm: 95 % after > record" in labels


def test_km_quantile_closed_form_equals_scipys_kaplan_meier() -> None:
    """Fails if the closed-form Kaplan–Meier quantile (share settled i/n, every step censored
    at the record) differs from scipy.stats.ecdf's estimate on CensoredData, with ties,
    settling times equal to the record, all and none settled, at shares on and off a step."""
    from scipy.stats import CensoredData, ecdf

    def scipy_quantile(t: np.ndarray, share: float) -> float:
        ok = np.isfinite(t)
        if not ok.any():
            return math.inf
        res = ecdf(CensoredData(uncensored=t[ok], right=np.full(int((~ok).sum()), RECORD)))
        q, p = res.cdf.quantiles, res.cdf.probabilities
        hit = np.flatnonzero((p >= share - 1e-12) & np.isin(q, t[ok]))
        return float(q[hit[0]]) if hit.size else math.inf

    rng = np.random.default_rng(3)
    checked = 0
    for n in (1, 2, 5, 10, 20, 37, 100):
        for unsettled in (0.0, 0.05, 0.5, 1.0):
            t = np.round(rng.uniform(0.0, RECORD, n), 2)  # rounded: ties
            t[rng.random(n) < unsettled] = math.nan
            t[: n // 7] = np.where(np.isfinite(t[: n // 7]), RECORD, math.nan)
            for share in (0.05, 0.1, 0.5, 0.9, 0.95, 1.0):
                assert km_quantile(t, RECORD, share) == scipy_quantile(t, share), (n, share)
                checked += 1
    assert checked == 7 * 4 * 6
