"""Wall-clock cost of an external law (``niasa.ExternalController``) per control sample.

What it measures
----------------
The median wall-clock time (``time.perf_counter``, after one warm-up run) of one
``niasa.simulate`` of the ALS-130H stage (noise on) following a 1 mm move, divided by the
samples simulated, for the factory PID as

* the built-in ``niasa.Pid`` (the law inlined in the Rust loop);
* niasa-control-ffi's own ``libniasa_control_ffi.so`` loaded as an ``ExternalController``
  (prefix ``niasa_pid_f64``): an indirect C call per sample;
* a numba ``cfunc`` PID (``ExternalController.from_cfunc``; skipped without numba);
* a plain-Python ``ctypes`` callback (a P law, for the order of magnitude): the interpreter per
  sample.

The first three give the same bits (checked here, as in tests/test_external.py). The per-sample
time includes the plant (friction substeps), the trace and the call's Python overhead; the
difference to the built-in row is the external call's cost.

How to run
----------
From the repository root, with niasa installed and cargo on the path::

    python benches/bench_external.py            # 2 s record (16000 samples)
    python benches/bench_external.py --quick    # 0.25 s record
"""

from __future__ import annotations

import argparse
import ctypes
import statistics
import sys
import time
from pathlib import Path

import niasa
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from test_external import STAGE, external, ffi_library, numba_pid


def per_sample(law: object, duration: float, repeats: int) -> tuple[float, np.ndarray]:
    """Median ns per sample of simulating ``law``, and its commands."""
    move = niasa.profiles.point_to_point(1e-3, 1.0)
    trace = niasa.simulate(STAGE, law, move, duration, seed=1)
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        niasa.simulate(STAGE, law, move, duration, seed=1)
        times.append(time.perf_counter() - t0)
    return statistics.median(times) / len(trace.t) * 1e9, trace.control


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--quick", action="store_true")
    args = ap.parse_args()
    duration, repeats = (0.25, 3) if args.quick else (2.0, 9)
    pid = niasa.tunings.factory(STAGE)
    laws: dict[str, object] = {
        "built-in Pid": pid,
        "ffi cdylib (niasa_pid_f64)": external(ffi_library(), "pid", pid),
    }
    try:
        laws["numba cfunc PID"] = numba_pid(STAGE, pid)
    except ImportError:
        print("numba not installed: no cfunc row")
    signature = ctypes.CFUNCTYPE(
        ctypes.c_double,
        *(ctypes.c_void_p,) * 2,
        ctypes.c_double,
        ctypes.c_int64,
        ctypes.c_double,
        ctypes.c_double,
    )
    kp, res = pid.kp, STAGE.encoder_resolution
    callback = signature(lambda p, s, r, c, v, a: kp * (r - c * res))
    python = niasa.ExternalController.from_cfunc(callback, state_size=8)
    base, reference = per_sample(pid, duration, repeats)
    print(f"{'law':32s} {'ns/sample':>10s} {'vs built-in':>12s}  same bits")
    for name, law in laws.items():
        ns, control = per_sample(law, duration, repeats)
        same = np.array_equal(control.view(np.uint64), reference.view(np.uint64))
        print(f"{name:32s} {ns:10.0f} {ns - base:+11.0f}  {same}")
    ns, _ = per_sample(python, min(duration, 0.25), max(1, repeats // 3))
    print(f"{'Python ctypes callback (P law)':32s} {ns:10.0f} {ns - base:+11.0f}  (other law)")


if __name__ == "__main__":
    main()
