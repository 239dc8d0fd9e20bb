"""The subprocess of the API fuzz test (``test_fuzz.py``): evaluates calls under a memory cap.

Usage: ``python fuzz_worker.py LIMIT_BYTES CPU_SECONDS``. Reads one call a line on stdin
(base64 of a pickled ``(target, kwargs)``), runs it, and writes one JSON line per call on
stdout: ``{"outcome": "ok" | "allowed" | "bad", "detail": ...}``. ``allowed`` is a niasa
error, ``TypeError`` or ``MemoryError``; ``bad`` is any other exception or a result holding a
non-finite number (:func:`non_finite`). A crash shows as the worker dying; a hang as the worker
killed by ``SIGXCPU`` after ``CPU_SECONDS`` of processor time in one call (``RLIMIT_CPU``:
processor time, not wall-clock time, so a loaded machine does not make a valid call a hang).
"""

from __future__ import annotations

import base64
import json
import os
import pickle
import resource
import sys
import tempfile
import warnings
from typing import Any

import numpy as np

DOCUMENTED_INFINITE = {("DahlFit", "ci"), ("DahlFit", "stderr")}
"""Fields whose values may be ±inf (never NaN): a parameter the data do not identify has an
infinite interval and standard error (``DahlFit.reason``)."""

DOCUMENTED_NAN_COLUMNS = (
    "settling_",
    "entry_",
    "in_position_noise",
    "reduction",
    "ci_",
    "p_value",
)
"""Table columns (name prefixes) in which NaN is a documented value: a step that did not
settle or enter a band within the record, an in-position window that does not fit, a reduction
whose base mean is below one sample period (``reason`` says so), a Wilcoxon p-value of two
identical arms (no nonzero difference to rank)."""


def non_finite(obj: Any, path: str = "result", infinite_ok: bool = False) -> list[str]:
    """Where a result holds a non-finite number a user would compute with: every float or complex
    array and scalar, inside tuples, lists, dicts, dataclasses (every field, e.g. all of a
    Trace's channels, a LoopTransmission's ``L``), tables and campaign results; the documented
    NaN and infinite values above excepted. Empty when the result is clean."""
    import dataclasses

    import niasa
    import pandas as pd

    def bad(values: np.ndarray) -> bool:
        if values.dtype.kind not in "fc":
            return False
        if infinite_ok:
            return bool(np.any(np.isnan(values)))
        return not bool(np.all(np.isfinite(values)))

    if isinstance(obj, np.ndarray | np.floating | np.complexfloating | float | complex):
        return [path] if bad(np.asarray(obj)) else []
    if isinstance(obj, tuple | list):
        return [p for k, o in enumerate(obj) for p in non_finite(o, f"{path}[{k}]", infinite_ok)]
    if isinstance(obj, dict):
        return [p for k, o in obj.items() for p in non_finite(o, f"{path}[{k!r}]", infinite_ok)]
    if isinstance(obj, pd.DataFrame):
        out = []
        for name in obj.columns:
            column = obj[name]
            if column.dtype.kind in "fc" and not str(name).startswith(DOCUMENTED_NAN_COLUMNS):
                out += non_finite(column.to_numpy(), f"{path}[{name!r}]", infinite_ok)
        return out + non_finite(obj.index.to_numpy(), f"{path}.index", infinite_ok)
    if isinstance(obj, niasa.CampaignResult):
        return non_finite(obj.steps, f"{path}.steps") + non_finite(
            obj.tolerances, f"{path}.tolerances"
        )
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        kind = type(obj).__name__
        return [
            p
            for f in dataclasses.fields(obj)
            for p in non_finite(
                getattr(obj, f.name), f"{path}.{f.name}", (kind, f.name) in DOCUMENTED_INFINITE
            )
        ]
    return []


def _settled(times: Any) -> np.ndarray:
    t = np.asarray(times, dtype=np.float64)
    return t[~np.isnan(t)]


def _file(content: bytes, suffix: str) -> str:
    fd, path = tempfile.mkstemp(suffix=suffix, prefix="niasa-fuzz-")
    with os.fdopen(fd, "wb") as f:
        f.write(content)
    return path


def _targets() -> dict[str, Any]:
    import niasa
    from niasa import identify
    from niasa.io import load_log

    stage = niasa.Stage.als130h()
    pid = niasa.tunings.factory(stage)
    move = niasa.profiles.point_to_point(1e-3, 1.0)
    one = niasa.StepPattern(up=1, back=1, passes=1)
    t = np.arange(400) / 8000.0
    x = 1e-6 * np.sin(2 * np.pi * 20 * t)
    current = niasa.Dahl(8.66e6, 0.64).force(x) / stage.force_constant
    trace = niasa.simulate(stage, pid, move, 0.3, seed=0)

    def campaign(**kw: Any) -> Any:
        kw.setdefault("progress", False)
        return niasa.campaign(stage, {"PID": pid}, move, one, **kw)

    def result_load(content: bytes) -> Any:
        return niasa.CampaignResult.load(_file(content, ".parquet"))

    def log(content: bytes, suffix: str, **kw: Any) -> Any:
        return load_log(_file(content, suffix), **kw)

    def reduction(**kw: Any) -> Any:
        res = campaign(record=0.6)
        return res.reduction("PID", "PID", **kw)

    def with_controller(ctrl: Any) -> Any:
        return niasa.simulate(stage, ctrl, move, 0.02)

    return {
        "Dahl": niasa.Dahl,
        "LuGre": niasa.LuGre,
        "LuGre.force": lambda t, x, z0: niasa.LuGre(8.66e6, 100.0, 0.0, 0.64, 0.8, 1e-3).force(
            t, x, z0
        ),
        "MaxwellSlip": niasa.MaxwellSlip,
        "MaxwellSlip.matching": lambda elements: niasa.MaxwellSlip.matching(
            stage.friction, elements
        ),
        "FrictionFeedforward": lambda model, drive: with_controller(
            niasa.FrictionFeedforward(
                pid, stage.friction if isinstance(model, str) and model == "dahl" else model, drive
            )
        ),
        "DisturbanceObserver": lambda **kw: with_controller(niasa.DisturbanceObserver(pid, **kw)),
        "ResetPid": lambda **kw: with_controller(niasa.ResetPid(pid, **kw)),
        "VariableGainIntegral": lambda **kw: with_controller(niasa.VariableGainIntegral(pid, **kw)),
        "Npid": lambda **kw: with_controller(niasa.Npid(pid, **kw)),
        "Higs": lambda **kw: with_controller(niasa.Higs(pid, **kw)),
        "ImpulsiveControl": lambda **kw: with_controller(niasa.ImpulsiveControl(pid, **kw)),
        "Dither": lambda **kw: with_controller(niasa.Dither(pid, **kw)),
        "Dahl.force": lambda path, f0: niasa.Dahl(8.66e6, 0.64).force(path, f0),
        "Stage": lambda **kw: stage.replace(**kw),
        "Pid": niasa.Pid,
        "Niasa": lambda **kw: niasa.Niasa(pid, **kw),
        "Start": niasa.Start,
        "point_to_point": niasa.profiles.point_to_point,
        "decaying_sine": niasa.profiles.decaying_sine,
        "simulate": lambda reference, duration, seed, start: niasa.simulate(
            stage,
            pid,
            move if isinstance(reference, str) and reference == "move" else reference,
            duration,
            seed,
            start=start,
        ),
        "simulate_stage": lambda **kw: niasa.simulate(stage.replace(**kw), pid, move, 0.05),
        "campaign": campaign,
        "StepPattern": niasa.StepPattern,
        "reduction": reduction,
        # NaN is the documented "not settled": the settled times must be finite.
        "settling_time": lambda tol: _settled(trace.settling_time(tol)),
        "linear_loop": lambda freqs: niasa.linear_loop(stage, pid, freqs),
        "loop_transmission": lambda drive, freqs: niasa.loop_transmission(stage, pid, drive, freqs),
        "fit_dahl": identify.fit_dahl,
        "friction_from_motion": lambda **kw: identify.friction_from_motion(
            kw.get("t", t), kw.get("position", x), kw.get("current", current), stage
        ),
        "identification_run": lambda **kw: identify.identification_run(stage, pid, **kw),
        "load_log": log,
        "CampaignResult.load": result_load,
    }


def _cpu_budget(seconds: int) -> None:
    """At most ``seconds`` more of processor time (this process and its threads), then
    ``SIGXCPU``."""
    usage = resource.getrusage(resource.RUSAGE_SELF)
    hard = resource.getrlimit(resource.RLIMIT_CPU)[1]
    soft = int(usage.ru_utime + usage.ru_stime) + 1 + seconds
    resource.setrlimit(
        resource.RLIMIT_CPU, (soft if hard == resource.RLIM_INFINITY else min(soft, hard), hard)
    )


def main() -> None:
    limit, cpu = int(sys.argv[1]), int(sys.argv[2])
    resource.setrlimit(resource.RLIMIT_AS, (limit, limit))
    warnings.simplefilter("ignore")
    import niasa

    targets = _targets()
    allowed = (niasa.NiasaError, TypeError, MemoryError)
    print(json.dumps({"ready": True}), flush=True)
    for line in sys.stdin:
        target, kwargs = pickle.loads(base64.b64decode(line))
        _cpu_budget(cpu)
        try:
            out = targets[target](**kwargs)
        except allowed as e:
            reply = {"outcome": "allowed", "detail": f"{type(e).__name__}: {e}"[:300]}
        except Exception as e:
            reply = {"outcome": "bad", "detail": f"{type(e).__name__}: {e}"[:2000]}
        else:
            where = non_finite(out)
            reply = {
                "outcome": "bad" if where else "ok",
                "detail": f"non-finite: {', '.join(where)}"[:2000] if where else "",
            }
        print(json.dumps(reply), flush=True)


if __name__ == "__main__":
    main()
