"""What every experiment of the reproduction shares: the stage, the tunings, counts, output."""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

from niasa import tunings
from niasa.control import Niasa, Pid
from niasa.friction import Dahl
from niasa.stage import Stage

if TYPE_CHECKING:
    from niasa.campaigns import CampaignResult, ShootoutResult
    from niasa.reproduce.evidence import StepEvidence
    from niasa.reproduce.exp_movers import Mechanism

__all__ = ["Context", "Counts"]


@dataclass(frozen=True)
class Counts:
    """Sizes of the experiments: the paper's (``full``) or reduced (``quick``)."""

    exp1_passes: int
    exp2_passes: int
    small_passes: int
    identification_runs: int
    settling_identifications: int
    sweep_frequencies: int
    sensitivity_passes: int
    example_traces: int = 3
    shootout_passes: int = 25
    """Passes of 10 steps per controller and plant of section 14's drift campaigns (the
    paper's 250 steps)."""
    shootout_stage_passes: tuple[int, int] = (25, 25)
    """Passes of 10 steps per compensator and plant in section 13's shoot-out, on the rigid and
    on the flexible stage (11 laws × 5 plants × 2 experiments × 2 stages). Quick mode keeps 20
    steps: at 13 steps or fewer the paired Wilcoxon test falls back to an exact permutation
    test (``scipy.stats.wilcoxon``, ties present), a second per cell."""
    mechanism_passes: int = 5
    """Passes of 10 steps per controller of each campaign of section 6's "what moves
    Experiment 2" table (the same in both modes: a dozen campaigns, each a sensitivity)."""

    @classmethod
    def full(cls) -> Counts:
        """The paper's counts: 250 and 500 steps, 300 runs per profile frequency, 250 settling
        data sets, 500-step small-step tests, 40-frequency sweeps."""
        return cls(25, 50, 50, 300, 250, 40, 10)

    @classmethod
    def quick(cls) -> Counts:
        """Reduced counts for a run of a few minutes: the step campaigns keep the paper's sizes
        (they are cheap), the identification studies, small steps and sweeps are cut."""
        return cls(25, 50, 10, 30, 50, 16, 2, shootout_passes=5, shootout_stage_passes=(2, 2))


@dataclass
class Context:
    """Shared by the experiments of one reproduction run."""

    out: Path
    seed: int = 0
    jobs: int | None = None
    quick: bool = False
    progress: bool | None = None
    figure_format: str = "png"
    """File format of the figures: png, svg or pdf."""
    dpi: int = 100
    """Resolution of raster figures [dots per inch]."""
    stage: Stage = field(default_factory=Stage.als130h)
    # What one experiment computes and others read (each computed once per run):
    campaigns: dict[str, CampaignResult] = field(default_factory=dict)
    """Paired step campaigns by key (``"exp1"``, ``"exp2"``, ``"exp2.mech.…"``, …)."""
    evidence: dict[tuple[str, str], StepEvidence] = field(default_factory=dict)
    """Re-simulated step evidence by (campaign key, controller name)."""
    shootouts: dict[str, ShootoutResult] = field(default_factory=dict)
    """The shoot-outs by experiment (``"exp1"``, ``"exp2"``)."""
    mechanisms: list[Mechanism] | None = None
    """Section 6's "what moves Experiment 2" campaigns, once run."""
    corners: dict[str, Any] | None = None
    """Experiment 2 over the derivative corners, once run."""

    @property
    def counts(self) -> Counts:
        return Counts.quick() if self.quick else Counts.full()

    @property
    def workers(self) -> int:
        return self.jobs or os.cpu_count() or 1

    @property
    def dahl(self) -> Dahl:
        """The stage's friction: the paper's Dahl model (the reproduction's experiments are
        about that model)."""
        friction = self.stage.friction
        if not isinstance(friction, Dahl):
            raise TypeError(f"the reproduction needs a Dahl stage, not {friction!r}")
        return friction

    @property
    def factory(self) -> Pid:
        """The first experiment's PID (Fig. 2: 100 Hz, 35°)."""
        return tunings.factory(self.stage)

    @property
    def high_performance(self) -> Pid:
        """The second experiment's PID with acceleration feedforward (Fig. 14: 315 Hz, 50°)."""
        return tunings.high_performance(self.stage)

    def niasa(self, pid: Pid, sigma_hat: float = 4e6) -> Niasa:
        """PID + NIASA with the paper's parameters (tau_d 0.01 s, fc_hat 0.6 N)."""
        return tunings.niasa_for(pid, sigma_hat=sigma_hat)

    def figure_path(self, name: str) -> Path:
        self.out.mkdir(parents=True, exist_ok=True)
        return self.out / name
