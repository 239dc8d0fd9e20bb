"""A standing fuzz test of the public API (issue 11).

Hypothesis draws arbitrary values — floats of every kind, huge and tiny magnitudes, integers
beyond 64 bits, strings (numeric or not), None, booleans, arrays of wrong shape and dtype — for
the arguments of every public constructor and function (each argument is either its valid
default or such a value, so that calls also get past the first check). Every call runs in a
worker subprocess under a memory cap (``RLIMIT_AS``) and a processor-time cap (``RLIMIT_CPU``;
``fuzz_worker.py``, many calls per subprocess); the only allowed outcomes are a result whose
numbers are finite (every array and scalar, documented NaN and infinite values excepted:
``fuzz_worker.non_finite``), a niasa error, ``TypeError`` or ``MemoryError``. A crash, a hang
or any other exception fails.

Each target runs twice: on the fixed regression set (Hypothesis derandomised: the same inputs
every run) and on inputs drawn from a random seed, new every run and printed with any failure
(``NIASA_FUZZ_SEED=<seed> pytest tests/test_fuzz.py`` reproduces it). CI runs
``NIASA_FUZZ_EXAMPLES`` examples in all (default 2000, spread over the targets and the two
sets); set it higher for a long run, e.g. ``NIASA_FUZZ_EXAMPLES=20000 pytest tests/test_fuzz.py``.
"""

from __future__ import annotations

import base64
import json
import os
import pickle
import queue
import random
import signal
import subprocess
import sys
import threading
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, given, seed, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

WORKER = Path(__file__).with_name("fuzz_worker.py")
MEMORY_CAP = 3 << 30
"""Address-space cap of the worker [bytes]: a call may not need more (MemoryError instead)."""
CPU_SECONDS = 300
"""Processor time a call may use [s] before it counts as a hang (the slowest valid calls drawn
take a few seconds): a limit on work, not on elapsed time, so a loaded machine cannot trip it."""
DEADLOCK = 3600.0
"""Wall-clock time [s] after which a call that has not answered counts as deadlocked (waiting
without computing, which the processor-time cap cannot see); a safety net, not a budget."""
EXAMPLES = int(os.environ.get("NIASA_FUZZ_EXAMPLES", "2000"))
SEED = int(os.environ.get("NIASA_FUZZ_SEED") or random.SystemRandom().randrange(2**32))
"""Seed of the random set, new every run unless ``NIASA_FUZZ_SEED`` is set."""

# -- arbitrary values -------------------------------------------------------------------------

HUGE_AND_TINY = [1e300, -1e300, 1e-300, -1e-300, 5e-324, 1.7976931348623157e308, 1e15, 1e9]
MAGNITUDES = st.sampled_from([*HUGE_AND_TINY, 1e6, 8e3, 2.0**53, -1.0, 0.0, -0.0, 0.5, 1.0, 3.0])
FLOATS = st.floats(allow_nan=True, allow_infinity=True) | MAGNITUDES | st.floats(-1e3, 1e3)
INTS = st.integers(-(2**70), 2**70) | st.sampled_from([0, 1, -1, 2**31, 2**32, 2**63, 2**64])
STRINGS = st.sampled_from(["8.66e6", "nan", "inf", "abc", "", "1"]) | st.text(max_size=4)
DTYPES = (
    hnp.floating_dtypes()
    | hnp.integer_dtypes()
    | st.sampled_from([np.dtype("U3"), np.dtype(complex), np.dtype(bool)])
)
ARRAYS = hnp.arrays(DTYPES, hnp.array_shapes(min_dims=0, max_dims=3, min_side=0, max_side=6))
ANY = (
    FLOATS
    | INTS
    | STRINGS
    | st.none()
    | st.booleans()
    | ARRAYS
    | st.lists(FLOATS, max_size=5)
    | st.just(np.linspace(0, 1e-6, 50))
)


def arg(default: Any) -> st.SearchStrategy[Any]:
    """The valid default or an arbitrary value."""
    return st.just(default) | ANY


STAGE_FIELDS = [
    "mass",
    "friction",
    "sample_rate",
    "force_constant",
    "current_limit",
    "encoder_resolution",
    "current_bandwidth",
    "substeps",
    "delay_samples",
    "sensor_noise",
    "force_noise",
    "bias_force",
    "viscous",
    "travel",
]
SOME_FIELDS = st.dictionaries(st.sampled_from(STAGE_FIELDS), ANY, min_size=1, max_size=2)
_T = np.arange(400) / 8000.0
_X = 1e-6 * np.sin(2 * np.pi * 20 * _T)
_F = np.tanh(_X / 1e-7) * 0.64

TARGETS: dict[str, st.SearchStrategy[dict[str, Any]]] = {
    "Dahl": st.fixed_dictionaries({"sigma": arg(8.66e6), "fc": arg(0.64), "shape": arg(1.0)}),
    "LuGre": st.fixed_dictionaries(
        {
            "sigma0": arg(8.66e6),
            "sigma1": arg(1000.0),
            "sigma2": arg(0.0),
            "fc": arg(0.64),
            "fs": arg(0.8),
            "vs": arg(1e-3),
        }
    ),
    "LuGre.force": st.fixed_dictionaries({"t": arg(_T), "x": arg(_X), "z0": arg(0.0)}),
    "MaxwellSlip": st.fixed_dictionaries(
        {"stiffness": arg([4e6, 4e6]), "slip_force": arg([0.3, 0.3])}
    ),
    "MaxwellSlip.matching": st.fixed_dictionaries({"elements": arg(8)}),
    "FrictionFeedforward": st.fixed_dictionaries({"model": arg("dahl"), "drive": arg("measured")}),
    "DisturbanceObserver": st.fixed_dictionaries({"mass": arg(1.8), "bandwidth_hz": arg(20.0)}),
    "ResetPid": st.fixed_dictionaries({"band": arg(7e-8)}),
    "VariableGainIntegral": st.fixed_dictionaries({"band": arg(7e-8), "gain": arg(10.0)}),
    "Npid": st.fixed_dictionaries({"band": arg(7e-8), "gain": arg(10.0)}),
    "Higs": st.fixed_dictionaries({"omega_h": arg(100.0), "k_h": arg(4e5), "band": arg(7e-8)}),
    "ImpulsiveControl": st.fixed_dictionaries(
        {"band": arg(7e-8), "pulse_width": arg(2e-3), "stiffness": arg(2e6), "rest": arg(8e-3)}
    ),
    "Dither": st.fixed_dictionaries(
        {
            "amplitude": arg(0.064),
            "frequency_hz": arg(1000.0),
            "off_band": arg(1e-8),
            "off_hold": arg(0.01),
        }
    ),
    "Dahl.force": st.fixed_dictionaries({"path": arg(_X), "f0": arg(0.0)}),
    "Stage": SOME_FIELDS,
    "simulate_stage": SOME_FIELDS,
    "Pid": st.fixed_dictionaries(
        {
            "kp": arg(1e5),
            "ki": arg(1e6),
            "kd": arg(100.0),
            "derivative_cutoff": arg(None),
            "kvff": arg(0.0),
            "kaff": arg(0.0),
        }
    ),
    "Niasa": st.fixed_dictionaries(
        {"tau_d": arg(0.01), "sigma_hat": arg(4e6), "fc_hat": arg(0.6), "shape": arg(1.0)}
    ),
    "Start": st.fixed_dictionaries(
        {
            "position": arg(None),
            "velocity": arg(0.0),
            "friction": arg(0.0),
            "friction_model": arg(0.0),
            "integrator": arg(0.0),
        }
    ),
    "point_to_point": st.fixed_dictionaries(
        {
            "distance": arg(1e-3),
            "accel": arg(1.0),
            "vmax": arg(None),
            "jerk": arg(None),
            "start": arg(0.0),
        }
    ),
    "decaying_sine": st.fixed_dictionaries(
        {
            "amplitude": arg(1e-6),
            "frequency": arg(8.0),
            "decay": arg(None),
            "duration": arg(1.0),
            "start": arg(0.0),
        }
    ),
    "simulate": st.fixed_dictionaries(
        {
            "reference": arg("move"),
            "duration": arg(0.05),
            "seed": arg(0),
            "start": st.just(None) | ANY,
        }
    ),
    "campaign": st.fixed_dictionaries(
        {
            "record": arg(0.6),
            "tolerances": arg([1e-7]),
            "seed": arg(0),
            "in_position_tol": arg(1e-7),
            "in_position_window": arg(0.1),
            "workers": arg(1),
            "warmup": arg(True),
        }
    ),
    "StepPattern": st.fixed_dictionaries({"up": arg(1), "back": arg(1), "passes": arg(1)}),
    "reduction": st.fixed_dictionaries(
        {"confidence": arg(0.95), "resamples": arg(100), "seed": arg(0)}
    ),
    "settling_time": st.fixed_dictionaries({"tol": arg(1e-7)}),
    "linear_loop": st.fixed_dictionaries({"freqs": arg([10.0, 100.0])}),
    "loop_transmission": st.fixed_dictionaries({"drive": arg(0.05), "freqs": arg([100.0])}),
    "fit_dahl": st.fixed_dictionaries(
        {
            "position": arg(_X),
            "friction": arg(_F),
            "shape": arg(1.0),
            "level": arg(0.95),
            "popsize": arg(5),
            "maxiter": arg(20),
            "tol": arg(0.01),
        }
    ),
    "friction_from_motion": st.fixed_dictionaries(
        {"t": arg(_T), "position": arg(_X), "current": arg(_F / 7.24)}
    ),
    "identification_run": st.fixed_dictionaries(
        {"frequency": arg(8.0), "amplitude": arg(1e-6), "decay": arg(None), "seed": arg(0)}
    ),
    "load_log": st.fixed_dictionaries(
        {
            "content": st.binary(max_size=300)
            | st.sampled_from([b"t,position,current\n0,0,0\n", "\ufefft,x\n".encode()]),
            "suffix": st.sampled_from([".csv", ".npz", ".txt"]),
            "rel_tol": arg(1e-3),
        }
    ),
    "CampaignResult.load": st.fixed_dictionaries({"content": st.binary(max_size=300)}),
}


# -- the worker -------------------------------------------------------------------------------


class Worker:
    """A worker subprocess evaluating calls; restarted after a crash or a hang."""

    def __init__(self) -> None:
        self.proc: subprocess.Popen[str] | None = None
        self.lines: queue.Queue[str | None] = queue.Queue()
        self.calls = 0

    def _start(self) -> None:
        self.proc = subprocess.Popen(
            [sys.executable, str(WORKER), str(MEMORY_CAP), str(CPU_SECONDS)],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
            env=dict(os.environ, RUST_BACKTRACE="0", OMP_NUM_THREADS="1"),
        )
        self.lines = queue.Queue()
        out, lines = self.proc.stdout, self.lines

        def pump() -> None:
            assert out is not None
            for line in out:
                lines.put(line)
            lines.put(None)

        threading.Thread(target=pump, daemon=True).start()
        ready = self.lines.get(timeout=120)
        assert ready is not None and json.loads(ready) == {"ready": True}, self._stderr()

    def _stderr(self) -> str:
        if self.proc is None or self.proc.stderr is None:
            return ""
        self.proc.kill()
        self.proc.wait()
        err = self.proc.stderr.read()[-3000:]
        self._close_pipes()
        return err

    def _close_pipes(self) -> None:
        assert self.proc is not None
        for pipe in (self.proc.stdin, self.proc.stdout, self.proc.stderr):
            if pipe is not None:
                pipe.close()

    def call(self, target: str, kwargs: dict[str, Any]) -> dict[str, str]:
        if self.proc is None or self.proc.poll() is not None:
            self._start()
        assert self.proc is not None and self.proc.stdin is not None
        self.calls += 1
        payload = base64.b64encode(pickle.dumps((target, kwargs))).decode()
        self.proc.stdin.write(payload + "\n")
        self.proc.stdin.flush()
        try:
            line = self.lines.get(timeout=DEADLOCK)
        except queue.Empty:
            self._stderr()
            self.proc = None
            return {"outcome": "hang", "detail": f"deadlocked: no answer within {DEADLOCK} s"}
        if line is None:
            self.proc.wait()
            killed = self.proc.returncode == -signal.SIGXCPU
            err = self._stderr()
            self.proc = None
            if killed:
                return {"outcome": "hang", "detail": f"more than {CPU_SECONDS} s of CPU time"}
            return {"outcome": "crash", "detail": err}
        return json.loads(line)

    def close(self) -> None:
        if self.proc is not None and self.proc.poll() is None:
            assert self.proc.stdin is not None
            self.proc.stdin.close()
            self.proc.wait(timeout=30)
            self._close_pipes()


@pytest.fixture(scope="module")
def worker():
    w = Worker()
    yield w
    w.close()


PER_TARGET = max(3, EXAMPLES // (2 * len(TARGETS)))


@pytest.mark.parametrize("inputs", ["regression", "random"])
@pytest.mark.parametrize("target", sorted(TARGETS))
def test_public_api_never_crashes_hangs_or_returns_non_finite_arrays(target, inputs, worker):
    """Fails if any call crashes, hangs, raises anything but a niasa error, ``TypeError`` or
    ``MemoryError``, or returns a non-finite number where none is documented."""
    index = sorted(TARGETS).index(target)

    @settings(
        max_examples=PER_TARGET,
        deadline=None,
        database=None,
        derandomize=inputs == "regression",
        suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
    )
    @given(TARGETS[target])
    def one(kwargs: dict[str, Any]) -> None:
        reply = worker.call(target, kwargs)
        assert reply["outcome"] in ("ok", "allowed"), (
            f"{target}(**{kwargs!r}) -> {reply['outcome']}: {reply['detail']}"
            + (f" [NIASA_FUZZ_SEED={SEED}]" if inputs == "random" else "")
        )

    if inputs == "random":
        one = seed(SEED + index)(one)
    try:
        one()
    except BaseException:
        if inputs == "random":
            print(f"fuzz seed of this run: NIASA_FUZZ_SEED={SEED}")
        raise


def test_oracle_sees_every_number_of_a_result():
    """Fails if the oracle looks only at some arrays: an all-NaN ``L`` of a loop transmission,
    an all-NaN integrator of a trace, a NaN inside a table or a dict, a NaN interval of a fit."""
    import dataclasses

    import niasa
    import pandas as pd
    from fuzz_worker import non_finite

    stage = niasa.Stage.als130h()
    pid = niasa.tunings.factory(stage)
    trace = niasa.simulate(stage, pid, niasa.profiles.point_to_point(1e-3, 1.0), 0.05)
    lin = niasa.linear_loop(stage, pid, [10.0, 100.0])
    assert non_finite(trace) == [] and non_finite(lin) == []
    nan = np.full(trace.t.size, np.nan)
    for channel in ("integrator", "control", "friction", "friction_model"):
        bad = dataclasses.replace(trace, **{channel: nan})
        assert non_finite(bad) == [f"result.{channel}"]
    assert non_finite(dataclasses.replace(lin, L=lin.L * np.nan)) == ["result.L"]
    assert non_finite((1.0, {"a": float("inf")})) == ["result[1]['a']"]
    table = pd.DataFrame({"peak_error": [np.nan], "settling_1e-07": [np.nan]})
    assert non_finite(table) == ["result['peak_error']"]
    fit = niasa.identify.fit_dahl(_X, _F, maxiter=5)
    unknown = dataclasses.replace(fit, ci={"sigma": (-np.inf, np.inf)})
    assert non_finite(unknown) == []
    assert non_finite(dataclasses.replace(fit, ci={"sigma": (np.nan, 1.0)})) == [
        "result.ci['sigma'][0]"
    ]
