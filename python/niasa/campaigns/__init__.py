"""Monte-Carlo step campaigns: many point-to-point steps per controller, settling statistics.

:func:`campaign` runs the paper's experiments (e.g. 25 passes of 5 steps up and 5 back) for
several controllers with paired friction draws and noise, in parallel, and returns a
:class:`CampaignResult` (per-step table, summaries, reductions with bootstrap intervals, plots,
Parquet round trip).
"""

from __future__ import annotations

from niasa.campaigns.pattern import StepPattern
from niasa.campaigns.result import CampaignResult
from niasa.campaigns.run import campaign
from niasa.campaigns.shootout import ShootoutResult, shootout
from niasa.campaigns.simd import set_simd, simd, simd_paths
from niasa.campaigns.sweep import SweepResult, sweep
from niasa.campaigns.tune import TuningResult, tune
from niasa.metrics import DEFAULT_TOLERANCES

__all__ = [
    "DEFAULT_TOLERANCES",
    "CampaignResult",
    "ShootoutResult",
    "StepPattern",
    "SweepResult",
    "TuningResult",
    "campaign",
    "set_simd",
    "shootout",
    "simd",
    "simd_paths",
    "sweep",
    "tune",
]
