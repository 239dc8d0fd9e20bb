"""The golden cases: fixed traces and campaign tables, each reduced to a SHA-256 digest.

Shared by the test (``tests/test_golden.py``) and the update script
(``scripts/update_golden.py``), so that both compute the same digests. Every case runs with the
default stage's noise (sensor and force) so that the digests cover the noise stream too.

Values are hashed with the sign of zero canonicalised (``x + 0.0`` maps -0.0 to +0.0): a plain
PID's model-friction channel is identically zero, and which sign that zero carries is not a
result (niasa 0.1 recorded -0.0 after a negative motion, from a zero-stiffness model that kept a
direction; the controller family records +0.0).
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Callable
from pathlib import Path

import niasa
import numpy as np
import pandas as pd
from niasa.trace import CHANNELS

GOLDEN = Path(__file__).with_name("golden.json")
STAGE = niasa.Stage.als130h()
FACTORY = niasa.tunings.factory(STAGE)
HIGH = niasa.tunings.high_performance(STAGE)
HIGH_NO_FF = HIGH.replace(kaff=0.0, kvff=0.0)
SAMPLED = HIGH.replace(feedforward_timing="sampled")
SLOW = niasa.profiles.point_to_point(5e-3, 1.0)
FAST = niasa.profiles.point_to_point(5e-3, 10.0)
LUGRE = niasa.LuGre(8.66e6, 3000.0, 0.5, 0.64, 0.8, 1e-3)
MAXWELL_SLIP = niasa.MaxwellSlip.matching(STAGE.friction, elements=8)
DAHL = STAGE.friction
ELASTOPLASTIC = niasa.Elastoplastic.matching(DAHL)
GMS = niasa.GeneralizedMaxwellSlip.matching(DAHL, elements=8)
COMPENSATORS = {
    "friction feedforward driven by the measurement": niasa.FrictionFeedforward(
        FACTORY, DAHL, "measured"
    ),
    "friction feedforward driven by the reference": niasa.FrictionFeedforward(
        FACTORY, DAHL, "reference"
    ),
    # The laws as they were before issue 23 mended their rules: pinned bit for bit.
    "disturbance observer": niasa.DisturbanceObserver(
        FACTORY, STAGE.mass, 20.0, integral="keep", proper=False
    ),
    "reset PID": niasa.ResetPid(FACTORY, 7.4e-8, mode="every"),
    # Issue 23's defaults and new laws.
    "disturbance observer, PD with proper Q": niasa.DisturbanceObserver(FACTORY, STAGE.mass, 50.0),
    "reset PID once per move": niasa.ResetPid(FACTORY, 7.4e-8),
    "nonlinear PID": niasa.Npid.default(FACTORY, DAHL),
    "HIGS": niasa.Higs.default(FACTORY, DAHL),
    "friction observer": niasa.FrictionObserver.default(FACTORY, DAHL),
    "impulsive control": niasa.ImpulsiveControl.default(FACTORY, DAHL, STAGE.mass),
    "variable-gain integral": niasa.VariableGainIntegral(FACTORY, 7.4e-8, 10.0),
    "dither": niasa.Dither(FACTORY, 0.064, 1000.0, 1e-8, 0.01),
}


def _bytes(values: np.ndarray) -> bytes:
    return (np.ascontiguousarray(values, dtype="<f8") + 0.0).tobytes()


def _trace_digest(trace: niasa.Trace) -> str:
    h = hashlib.sha256()
    for c in CHANNELS:
        h.update(_bytes(getattr(trace, c)))
    return h.hexdigest()


def _table_digest(df: pd.DataFrame) -> str:
    h = hashlib.sha256()
    for name in df.columns:
        h.update(str(name).encode())
        h.update(_bytes(df[name].to_numpy(dtype=np.float64)))
    return h.hexdigest()


def _campaign(
    controllers: dict[str, niasa.Pid | niasa.Niasa],
    move: object,
    passes: int = 2,
    stage: niasa.Stage = STAGE,
) -> str:
    res = niasa.campaign(
        stage,
        controllers,
        move,  # type: ignore[arg-type]
        niasa.StepPattern(up=2, back=2, passes=passes),
        record=0.3,
        in_position_window=0.1,
        seed=5,
        workers=1,
        progress=False,
    )
    numeric = res.steps.select_dtypes(include=["number", "bool"])
    return _table_digest(numeric.astype(np.float64))


CASES: dict[str, Callable[[], str]] = {
    "simulate factory PID": lambda: _trace_digest(
        niasa.simulate(STAGE, FACTORY, SLOW, 0.3, seed=3)
    ),
    "simulate factory PID+NIASA": lambda: _trace_digest(
        niasa.simulate(STAGE, niasa.tunings.niasa_for(FACTORY), SLOW, 0.3, seed=3)
    ),
    "simulate high-performance PID without feedforward": lambda: _trace_digest(
        niasa.simulate(STAGE, HIGH_NO_FF, FAST, 0.2, seed=4)
    ),
    "simulate high-performance PID+NIASA without feedforward": lambda: _trace_digest(
        niasa.simulate(STAGE, niasa.tunings.niasa_for(HIGH_NO_FF), FAST, 0.2, seed=4)
    ),
    "simulate high-performance PID with feedforward": lambda: _trace_digest(
        niasa.simulate(STAGE, HIGH, FAST, 0.2, seed=4)
    ),
    "simulate high-performance PID+NIASA with feedforward": lambda: _trace_digest(
        niasa.simulate(STAGE, niasa.tunings.niasa_for(HIGH), FAST, 0.2, seed=4)
    ),
    # The sampled form is niasa 0.1's feedforward, bit for bit: these digests are those that the
    # two cases above had before the interval rule became the default.
    "simulate high-performance PID with sampled feedforward": lambda: _trace_digest(
        niasa.simulate(STAGE, SAMPLED, FAST, 0.2, seed=4)
    ),
    "simulate high-performance PID+NIASA with sampled feedforward": lambda: _trace_digest(
        niasa.simulate(STAGE, niasa.tunings.niasa_for(SAMPLED), FAST, 0.2, seed=4)
    ),
    # One trace per friction model of the family (the Dahl plant is the cases above) and per
    # controller kind (PID and PID+NIASA are the cases above); recorded from the build of
    # issue 18, they pin the behaviour as it was then.
    "simulate factory PID on LuGre friction": lambda: _trace_digest(
        niasa.simulate(STAGE.replace(friction=LUGRE), FACTORY, SLOW, 0.3, seed=3)
    ),
    "simulate factory PID on Maxwell-slip friction": lambda: _trace_digest(
        niasa.simulate(STAGE.replace(friction=MAXWELL_SLIP), FACTORY, SLOW, 0.3, seed=3)
    ),
    # Recorded from the build of issue 22's performance work (the models' and the mode's
    # arithmetic as it is since then).
    "simulate factory PID on elastoplastic friction": lambda: _trace_digest(
        niasa.simulate(STAGE.replace(friction=ELASTOPLASTIC), FACTORY, SLOW, 0.3, seed=3)
    ),
    "simulate factory PID on generalized Maxwell-slip friction": lambda: _trace_digest(
        niasa.simulate(STAGE.replace(friction=GMS), FACTORY, SLOW, 0.3, seed=3)
    ),
    "simulate factory PID+NIASA on the flexible stage": lambda: _trace_digest(
        niasa.simulate(
            niasa.Stage.als130h_flexible(), niasa.tunings.niasa_for(FACTORY), SLOW, 0.3, seed=3
        )
    ),
    "simulate factory PID without friction": lambda: _trace_digest(
        niasa.simulate(STAGE.replace(friction=None), FACTORY, SLOW, 0.3, seed=3)
    ),
    **{
        f"simulate factory PID with {name}": (
            lambda controller=controller: _trace_digest(
                niasa.simulate(STAGE, controller, SLOW, 0.3, seed=3)
            )
        )
        for name, controller in COMPENSATORS.items()
    },
    "campaign factory PID and PID+NIASA": lambda: _campaign(
        {"PID": FACTORY, "PID+NIASA": niasa.tunings.niasa_for(FACTORY)}, SLOW
    ),
    "campaign high-performance PID and PID+NIASA with feedforward": lambda: _campaign(
        {"PID": HIGH, "PID+NIASA": niasa.tunings.niasa_for(HIGH)}, FAST
    ),
    "campaign high-performance PID and PID+NIASA with sampled feedforward": lambda: _campaign(
        {"PID": SAMPLED, "PID+NIASA": niasa.tunings.niasa_for(SAMPLED)}, FAST
    ),
    # Four passes: each controller's chains run as one batch of four lanes in lock-step (the
    # vector kernel of the "avx2" path); no quantisation, so that an ulp of a lane's position
    # reaches the table. Recorded on the "portable" path (issue 25).
    "campaign factory PID and PID+NIASA in four-lane batches without quantisation": lambda: (
        _campaign(
            {"PID": FACTORY, "PID+NIASA": niasa.tunings.niasa_for(FACTORY)},
            FAST,
            passes=4,
            stage=STAGE.replace(encoder_resolution=0.0),
        )
    ),
}


def stored() -> dict[str, str]:
    """The recorded digests, by case name."""
    return json.loads(GOLDEN.read_text()) if GOLDEN.exists() else {}
