"""Wall-clock benchmark of ``niasa.simulate`` against two pure-Python peers.

What it measures
----------------
The median wall-clock time (``time.perf_counter``, several repeats after one warm-up run) of one
closed-loop simulation, and the control samples simulated per second, for

* ``niasa.simulate`` (the Rust core, called from Python; the time includes sampling the
  reference profile and building the returned ``Trace``);
* the same loop as a discrete-time python-control nonlinear I/O system (``control.nlsys`` with
  ``dt = T``, run by ``control.input_output_response``); its update function does one whole
  control sample, plant substeps included;
* the same loop as a plain Python ``for`` loop over Python floats.

All three simulate the same thing: the ALS-130H stage with noise off
(``Stage.als130h(noise=False)``: mass, 8 kHz sampling, encoder quantisation, one sample of
computational delay, amplifier current limit, exact Dahl friction with velocity-Verlet substeps)
under the factory PID with NIASA
(``Niasa(pid, 0.01, 4e6, 0.6)``), following a 5 mm point-to-point move at 1 m/s². The peers
follow niasa-core's arithmetic (sim.rs, plant.rs, control/, friction/dahl.rs) operation by
operation, so their position and measured-position records are checked against niasa's and the
largest differences are printed; they should be zero, or at the rounding level. The peers' times
include sampling the reference profile, as niasa's does; building the python-control system
object is not timed.

The ratio column is niasa's time divided by the peer's, for the same record (below 1: niasa is
faster). All three run the full record.

How to run
----------
From the repository root, with niasa and python-control installed
(``pip install -e ".[bench]"``)::

    python benches/bench_python.py            # 0.5 s record (4000 samples)
    python benches/bench_python.py --quick    # 0.1 s record, fewer repeats
"""

from __future__ import annotations

import argparse
import math
import platform
import statistics
import sys
import time
from collections.abc import Callable
from typing import Any

import control
import niasa
import numpy as np

TAU_D = 0.01
SIGMA_HAT = 4e6
FC_HAT = 0.6
DISTANCE = 5e-3
ACCEL = 1.0


class Constants:
    """Per-run constants of the loop, computed as niasa-core computes them."""

    def __init__(self, stage: niasa.Stage, ctrl: niasa.Niasa) -> None:
        pid = ctrl.pid
        fr = stage.friction
        # The peers implement this loop only; refuse a stage or controller that needs more.
        unsupported = {
            "sensor/force noise": stage.sensor_noise != 0.0 or stage.force_noise != 0.0,
            "bias force": stage.bias_force != 0.0,
            "viscous damping": stage.viscous != 0.0,
            "current-loop lag": stage.current_bandwidth is not None,
            "delay_samples != 1": stage.delay_samples != 1,
            "no friction / shape != 1": fr is None or fr.shape != 1.0 or ctrl.shape != 1.0,
            "no derivative filter": pid.derivative_cutoff is None,
            "feedforward": pid.kvff != 0.0 or pid.kaff != 0.0,
            "no quantisation": stage.encoder_resolution <= 0.0,
        }
        bad = [name for name, flag in unsupported.items() if flag]
        if bad:
            raise SystemExit(f"peers do not model: {', '.join(bad)}")
        assert fr is not None
        self.period = period = 1.0 / stage.sample_rate
        self.substeps = stage.substeps
        self.h = period / stage.substeps
        self.half_h = 0.5 * self.h
        self.inv_m = 1.0 / stage.mass
        self.kf_m = stage.force_constant * self.inv_m
        self.inv_kf = 1.0 / stage.force_constant
        self.i_max = stage.current_limit
        self.f_max = stage.force_constant * stage.current_limit
        self.res = stage.encoder_resolution
        self.inv_res = 1.0 / stage.encoder_resolution
        self.fc = fr.fc
        self.rate = fr.sigma / fr.fc
        self.kp = pid.kp
        self.alpha = math.exp(-2.0 * math.pi * pid.derivative_cutoff * period)
        self.kd_gain = pid.kd * (1.0 - self.alpha) / period
        self.ki_t = pid.ki * period
        self.slope_t = period / ctrl.tau_d
        self.sigma_hat = ctrl.sigma_hat
        self.rate_hat = ctrl.sigma_hat / ctrl.fc_hat


def quantise(x: float, res: float, inv_res: float) -> float:
    """``round(x / res) * res`` with Rust's rounding (half away from zero)."""
    z = x * inv_res
    r = math.floor(z)
    f = z - r
    if f > 0.5 or (f == 0.5 and z >= 0.0):
        r += 1.0
    return r * res


def reference(profile: niasa.profiles.PointToPoint, n: int, fs: float) -> np.ndarray:
    """Reference positions at ``k / fs``, as niasa.simulate samples them."""
    return profile.sample(np.arange(n, dtype=np.float64) / fs)[0]


# --------------------------------------------------------------------------------------------
# Peer 1: plain Python loop.
# --------------------------------------------------------------------------------------------


def plain_python(c: Constants, profile: Any, n: int) -> tuple[np.ndarray, np.ndarray]:
    """The loop over Python floats; returns (position, measured) at each sample."""
    r_all = reference(profile, n, 1.0 / c.period).tolist()
    exp, floor = math.exp, math.floor
    res, inv_res = c.res, c.inv_res
    kp, alpha, kd_gain, ki_t, slope_t = c.kp, c.alpha, c.kd_gain, c.ki_t, c.slope_t
    sigma_hat, rate_hat, f_max = c.sigma_hat, c.rate_hat, c.f_max
    inv_kf, i_max, kf_m, inv_m = c.inv_kf, c.i_max, c.kf_m, c.inv_m
    fc, rate, h, half_h, substeps = c.fc, c.rate, c.h, c.half_h, c.substeps
    last = substeps - 1
    # Plant: at rest on the reference with no friction force (Dahl s = +1, y = 1).
    x, v, s, y = r_all[0], 0.0, 1.0, 1.0
    # Controller: first measurement, zero integral and derivative, model force 0.
    xm_prev = quantise(x, res, inv_res)
    e_prev = r_all[0] - xm_prev
    integral, deriv, sh, yh = 0.0, 0.0, 1.0, 1.0
    pending = integral
    pos = [0.0] * n
    meas = [0.0] * n
    for k in range(n):
        # Encoder.
        z = x * inv_res
        q = floor(z)
        f = z - q
        if f > 0.5 or (f == 0.5 and z >= 0.0):
            q += 1.0
        xm = q * res
        # Controller with NIASA model.
        e = r_all[k] - xm
        dx = xm - xm_prev
        if dx * sh < 0.0:
            sh = -sh
            yh = 2.0 - yh
        yh *= exp(-rate_hat * abs(dx))
        xm_prev = xm
        integral += (ki_t + slope_t * (sigma_hat * yh)) * e
        integral = min(max(integral, -f_max), f_max)
        deriv = alpha * deriv + kd_gain * (e - e_prev)
        e_prev = e
        u = kp * e + integral + deriv
        # One-sample delay, amplifier.
        applied, pending = pending, u
        i_cmd = min(max(applied * inv_kf, -i_max), i_max)
        pos[k] = x
        meas[k] = xm
        # Plant: velocity Verlet with exact Dahl updates.
        a_mot = kf_m * i_cmd
        v += half_h * (a_mot - s * fc * (1.0 - y) * inv_m)
        for j in range(substeps):
            dx = h * v
            x += dx
            if dx * s < 0.0:
                s = -s
                y = 2.0 - y
            y *= exp(-rate * abs(dx))
            v += (half_h if j == last else h) * (a_mot - s * fc * (1.0 - y) * inv_m)
    return np.array(pos), np.array(meas)


# --------------------------------------------------------------------------------------------
# Peer 2: python-control discrete-time nonlinear I/O system.
# --------------------------------------------------------------------------------------------

STATES = ["x", "v", "s", "y", "I", "D", "e_prev", "xm_prev", "s_hat", "y_hat", "u_delayed"]


def control_system(c: Constants) -> control.NonlinearIOSystem:
    """The closed loop as one discrete-time nlsys; input: reference, outputs: x and measured."""
    exp = math.exp
    res, inv_res = c.res, c.inv_res
    kp, alpha, kd_gain, ki_t, slope_t = c.kp, c.alpha, c.kd_gain, c.ki_t, c.slope_t
    sigma_hat, rate_hat, f_max = c.sigma_hat, c.rate_hat, c.f_max
    inv_kf, i_max, kf_m, inv_m = c.inv_kf, c.i_max, c.kf_m, c.inv_m
    fc, rate, h, half_h, substeps = c.fc, c.rate, c.h, c.half_h, c.substeps
    last = substeps - 1

    def update(t: float, state: np.ndarray, inp: np.ndarray, params: dict) -> list[float]:
        x, v, s, y, integral, deriv, e_prev, xm_prev, sh, yh, pending = state.tolist()
        xm = quantise(x, res, inv_res)
        e = float(inp[0]) - xm
        dx = xm - xm_prev
        if dx * sh < 0.0:
            sh = -sh
            yh = 2.0 - yh
        yh *= exp(-rate_hat * abs(dx))
        integral += (ki_t + slope_t * (sigma_hat * yh)) * e
        integral = min(max(integral, -f_max), f_max)
        deriv = alpha * deriv + kd_gain * (e - e_prev)
        u = kp * e + integral + deriv
        i_cmd = min(max(pending * inv_kf, -i_max), i_max)
        a_mot = kf_m * i_cmd
        v += half_h * (a_mot - s * fc * (1.0 - y) * inv_m)
        for j in range(substeps):
            dx = h * v
            x += dx
            if dx * s < 0.0:
                s = -s
                y = 2.0 - y
            y *= exp(-rate * abs(dx))
            v += (half_h if j == last else h) * (a_mot - s * fc * (1.0 - y) * inv_m)
        return [x, v, s, y, integral, deriv, e, xm, sh, yh, u]

    def output(t: float, state: np.ndarray, inp: np.ndarray, params: dict) -> list[float]:
        x = float(state[0])
        return [x, quantise(x, res, inv_res)]

    return control.nlsys(
        update,
        output,
        inputs=["r"],
        outputs=["x", "xm"],
        states=STATES,
        dt=c.period,
        name="niasa_loop",
    )


def initial_state(c: Constants, r0: float) -> list[float]:
    """Plant at rest on the reference, friction and model force 0, controller as niasa starts it."""
    xm0 = quantise(r0, c.res, c.inv_res)
    return [r0, 0.0, 1.0, 1.0, 0.0, 0.0, r0 - xm0, xm0, 1.0, 1.0, 0.0]


def python_control(
    sys_: control.NonlinearIOSystem, c: Constants, profile: Any, n: int
) -> tuple[np.ndarray, np.ndarray]:
    """Runs the nlsys over ``n`` samples; returns (position, measured)."""
    t = np.arange(n, dtype=np.float64) * c.period
    r = reference(profile, n, 1.0 / c.period)
    resp = control.input_output_response(sys_, t, r, initial_state(c, float(r[0])))
    return resp.outputs[0], resp.outputs[1]


# --------------------------------------------------------------------------------------------
# Timing and report.
# --------------------------------------------------------------------------------------------


def median_time(fn: Callable[[], Any], repeats: int) -> tuple[float, Any]:
    """Median of ``repeats`` timed calls after one warm-up call; also the warm-up's result."""
    result = fn()
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times), result


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="0.1 s record, fewer repeats")
    args = parser.parse_args(argv)

    duration = 0.1 if args.quick else 0.5
    reps_niasa, reps_py, reps_pc = (21, 3, 3) if args.quick else (101, 7, 5)

    stage = niasa.Stage.als130h(noise=False)
    pid = niasa.tunings.factory(stage)
    ctrl = niasa.Niasa(pid, TAU_D, SIGMA_HAT, FC_HAT)
    profile = niasa.profiles.point_to_point(DISTANCE, ACCEL)
    c = Constants(stage, ctrl)
    n = round(duration * stage.sample_rate)
    nl = control_system(c)

    t_niasa, trace = median_time(
        lambda: niasa.simulate(stage, ctrl, profile, duration, noise=False), reps_niasa
    )
    t_py, (x_py, xm_py) = median_time(lambda: plain_python(c, profile, n), reps_py)
    t_pc, (x_pc, xm_pc) = median_time(lambda: python_control(nl, c, profile, n), reps_pc)

    print(
        f"niasa {niasa.__version__}, python-control {control.__version__}, numpy "
        f"{np.__version__}, Python {platform.python_version()} ({sys.platform}, "
        f"{platform.machine()})"
    )
    print(
        f"ALS-130H, noise off, factory PID + NIASA, {DISTANCE * 1e3:g} mm move at {ACCEL:g} m/s², "
        f"{stage.sample_rate / 1e3:g} kHz, {stage.substeps} substeps/sample"
    )
    print()
    header = (
        f"{'implementation':<22}{'samples':>8}{'repeats':>8}{'median [s]':>12}"
        f"{'samples/s':>12}{'niasa/peer':>12}{'max|dx| [m]':>13}{'max|dxm| [m]':>14}"
    )
    print(header)
    print("-" * len(header))
    rows = [
        ("niasa.simulate", n, reps_niasa, t_niasa, None, None),
        ("plain Python loop", n, reps_py, t_py, x_py, xm_py),
        ("python-control nlsys", n, reps_pc, t_pc, x_pc, xm_pc),
    ]
    for name, m, reps, t, x, xm in rows:
        ratio = t_niasa / t
        if x is None:
            dx = dxm = "-"
        else:
            dx = f"{np.max(np.abs(x - trace.position[:m])):.3g}"
            dxm = f"{np.max(np.abs(xm - trace.measured[:m])):.3g}"
        print(f"{name:<22}{m:>8}{reps:>8}{t:>12.4g}{m / t:>12.3g}{ratio:>12.3g}{dx:>13}{dxm:>14}")
    print()
    print("niasa/peer: niasa's median time / the peer's (below 1: niasa is faster).")
    print("max|dx|, max|dxm|: largest difference from niasa's position / measured records.")


if __name__ == "__main__":
    main()
