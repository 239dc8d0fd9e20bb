"""Friction identification (paper sections 5–6), on simulated and measured data.

From position and motor current to Dahl parameters with uncertainty:

* :func:`friction_from_motion` — friction = force constant × current − mass × acceleration;
* :func:`fit_dahl` → :class:`DahlFit` — differential evolution, then least squares;
* :func:`identification_run`, :func:`profile_study` — the decaying-sinusoid profile (Fig. 7,
  Table 1) on the simulated stage, with recovery errors against the known truth;
* :func:`from_settling`, :func:`settling_study` — identification from settling (Table 2);
* :func:`step_response_test` — where pre-rolling takes over from the linear response (§5.1).

Measured logs (:func:`niasa.io.load_log`) go through the same functions.
"""

from __future__ import annotations

from niasa.identify.dahl_fit import DahlFit, fit_dahl
from niasa.identify.profile import (
    IdentificationRun,
    identification_run,
    max_frequency,
    profile_study,
)
from niasa.identify.separation import Separation, friction_from_motion
from niasa.identify.settling import SettlingIdentification, from_settling, settling_study
from niasa.identify.step_test import StepTest, step_response_test
from niasa.identify.study import StudyResult

__all__ = [
    "DahlFit",
    "IdentificationRun",
    "Separation",
    "SettlingIdentification",
    "StepTest",
    "StudyResult",
    "fit_dahl",
    "friction_from_motion",
    "from_settling",
    "identification_run",
    "max_frequency",
    "profile_study",
    "settling_study",
    "step_response_test",
]
