"""niasa.ExternalController: a law from a shared library (niasa-control-ffi's C ABI) or a numba
``cfunc`` in niasa's loop. The project's own cdylib, loaded as an external law, reproduces the
built-in Pid, Niasa and friction feedforward bit for bit (simulate and a paired campaign), its
f32 build loaded with ``precision="f32"`` the built-in ``controller_precision="f32"`` runs;
a numba PID written in
pid.rs's operation order reproduces the built-in Pid bit for bit."""

from __future__ import annotations

import ctypes
import os
import pickle
from pathlib import Path
from typing import Any

import niasa
import numpy as np
import pandas as pd
import pytest
from ffi_build import ffi_artifact
from niasa import profiles, tunings
from niasa.control.external import _UPDATE

ROOT = Path(__file__).resolve().parents[1]
STAGE = niasa.Stage.als130h()
MOVE = profiles.point_to_point(1e-3, 1.0)
DURATION = 0.12  # s
STATE_SIZE = 1024  # bytes: more than any niasa-control f64 state struct


class _Gains(ctypes.Structure):
    _fields_ = [(n, ctypes.c_double) for n in ("kp", "ki", "kd", "cutoff", "kvff", "kaff")]


class _Loop(ctypes.Structure):
    _fields_ = [(n, ctypes.c_double) for n in ("period", "force_limit", "resolution")]


def ffi_library() -> Path:
    """The release cdylib of niasa-control-ffi (built by cargo if stale)."""
    return ffi_artifact("libniasa_control_ffi.so")


@pytest.fixture(scope="module")
def library() -> Path:
    return ffi_library()


Extra = float | int | tuple[float, ...]
"""An ``_init`` argument after the gains and the loop: a double, a ``uint32_t`` or an array of
doubles."""


def _c_argument(x: Extra) -> tuple[Any, Any]:
    """The ctypes type and value of ``x``."""
    if isinstance(x, tuple):
        return ctypes.POINTER(ctypes.c_double), (ctypes.c_double * len(x))(*x)
    if isinstance(x, int):
        return ctypes.c_uint32, x
    return ctypes.c_double, x


def _split(law: str) -> tuple[str, str]:
    """The C ABI's law name and its init's suffix: ``"friction_feedforward:lugre"`` is
    ``niasa_friction_feedforward_<t>_init_lugre`` (one init per model), ``"pid"`` ``_init``."""
    name, _, model = law.partition(":")
    return name, f"_{model}" if model else ""


def ffi_params(
    library: Path, law: str, pid: niasa.Pid, *extra: Extra, precision: str = "f64"
) -> bytes:
    """The parameter struct the ffi's own ``niasa_<law>_<precision>_init`` fills on STAGE."""
    lib = ctypes.CDLL(str(library))
    name, suffix = _split(law)
    init = getattr(lib, f"niasa_{name}_{precision}_init{suffix}")
    init.restype = ctypes.c_int32
    args = [_c_argument(x) for x in extra]
    init.argtypes = [ctypes.c_void_p, ctypes.POINTER(_Gains), ctypes.POINTER(_Loop)]
    init.argtypes += [t for t, _ in args]
    gains = _Gains(pid.kp, pid.ki, pid.kd, pid.derivative_cutoff or 0.0, pid.kvff, pid.kaff)
    lp = _Loop(1.0 / STAGE.sample_rate, STAGE.force_constant * STAGE.current_limit)
    lp.resolution = STAGE.encoder_resolution
    out = (ctypes.c_uint64 * 512)()
    assert init(out, gains, lp, *(v for _, v in args)) == 0
    return bytes(out)


def external(
    library: Path, law: str, controller: Any, *extra: Extra, precision: str = "f64"
) -> niasa.ExternalController:
    pid = controller if isinstance(controller, niasa.Pid) else controller.pid
    return niasa.ExternalController(
        str(library),
        f"niasa_{_split(law)[0]}_{precision}",
        ffi_params(library, law, pid, *extra, precision=precision),
        state_size=STATE_SIZE,
        pid=pid,
        precision=precision,  # type: ignore[arg-type]
    )


def _laws() -> dict[str, tuple[str, Any, tuple[Extra, ...]]]:
    pid = tunings.factory(STAGE)
    aff = tunings.high_performance(STAGE)
    nm = niasa.Niasa(aff, tau_d=0.01, sigma_hat=4e6, fc_hat=0.6, shape=1.5)
    dahl = niasa.FrictionFeedforward.default(pid, STAGE.friction)
    d = dahl.model
    slip = niasa.FrictionFeedforward(
        aff, niasa.MaxwellSlip.matching(niasa.Dahl(4e6, 0.6), 8), drive="reference"
    )
    k, f = slip.model.stiffness, slip.model.slip_force
    lugre = niasa.FrictionFeedforward(
        pid, niasa.LuGre(8.66e6, 4e3, 0.5, 0.64, 0.8, 1e-3), drive="reference"
    )
    m = lugre.model
    gms = niasa.FrictionFeedforward(
        aff,
        niasa.GeneralizedMaxwellSlip.matching(
            niasa.Dahl(4e6, 0.6), 8, sigma1=300.0, fs_ratio=1.3, attraction=600.0
        ),
    )
    g = gms.model
    rate_law = (g.sigma1, g.sigma2, g.vs, g.fs_ratio, g.attraction)
    ep = niasa.FrictionFeedforward(
        pid, niasa.Elastoplastic(8.66e6, 4e3, 0.5, 0.64, 0.8, 1e-3, 5e-8)
    )
    e = ep.model
    bristles = (e.sigma0, e.sigma1, e.sigma2, e.fc, e.fs, e.vs, e.z_ba)
    return {
        "pid": ("pid", pid, ()),
        "pid_aff": ("pid", aff, ()),
        "pid_niasa": ("niasa", nm, (nm.tau_d, nm.sigma_hat, nm.fc_hat, nm.shape)),
        "ff_dahl": ("friction_feedforward:dahl", dahl, (0, d.sigma, d.fc, d.shape)),
        "ff_maxwell_slip_reference": (
            "friction_feedforward:maxwell_slip",
            slip,
            (1, tuple(k), tuple(f), len(k)),
        ),
        "ff_lugre_reference": (
            "friction_feedforward:lugre",
            lugre,
            (1, m.sigma0, m.sigma1, m.sigma2, m.fc, m.fs, m.vs),
        ),
        "ff_gms": (
            "friction_feedforward:gms",
            gms,
            (0, tuple(g.stiffness), tuple(g.slip_force), len(g.stiffness), *rate_law),
        ),
        "ff_elastoplastic": ("friction_feedforward:elastoplastic", ep, (0, *bristles)),
    }


LAWS = _laws()


def same_bits(a: np.ndarray, b: np.ndarray) -> bool:
    return bool(np.array_equal(a.view(np.uint64), b.view(np.uint64)))


@pytest.mark.parametrize("name", list(LAWS))
def test_own_library_reproduces_the_builtin_law(library: Path, name: str) -> None:
    """Fails if the external path feeds the law other inputs than the built-in one (reference,
    counts, feedforward timing, start state) or loses a bit on the way."""
    law, builtin, extra = LAWS[name]
    ours = external(library, law, builtin, *extra)
    a = niasa.simulate(STAGE, builtin, MOVE, DURATION, seed=3)
    b = niasa.simulate(STAGE, ours, MOVE, DURATION, seed=3)
    assert np.any(a.control != 0.0)
    assert same_bits(a.control, b.control)
    assert same_bits(a.position, b.position)


@pytest.mark.parametrize("name", list(LAWS))
def test_own_f32_library_reproduces_the_builtin_f32_build(library: Path, name: str) -> None:
    """Fails if ``precision="f32"`` calls another signature than the count-reference f32 one,
    or feeds the law other inputs than ``controller_precision="f32"`` feeds the built-in f32
    build (the reference and the reading in counts rounded ties to even, f32 feedforward, the
    start), or loses a bit of the f32 command on the way back; or if the f32 law does not
    survive pickling (a process pool, a dask worker) as an f32 law."""
    law, builtin, extra = LAWS[name]
    ours = external(library, law, builtin, *extra, precision="f32")
    a = niasa.simulate(STAGE, builtin, MOVE, DURATION, seed=3, controller_precision="f32")
    b = niasa.simulate(STAGE, ours, MOVE, DURATION, seed=3)
    f64 = niasa.simulate(STAGE, builtin, MOVE, DURATION, seed=3)
    assert not same_bits(a.control, f64.control), "the built-in law ran in f64"
    assert same_bits(a.control, b.control)
    assert same_bits(a.position, b.position)
    c = niasa.simulate(STAGE, ours, MOVE, DURATION, seed=3, controller_precision="f32")
    assert same_bits(a.control, c.control)
    back = pickle.loads(pickle.dumps(ours))
    assert back.precision == "f32"
    assert same_bits(a.control, niasa.simulate(STAGE, back, MOVE, DURATION, seed=3).control)


def test_f32_precision_errors_name_it(library: Path) -> None:
    """Fails if an f64 law is run when ``controller_precision="f32"`` asks for f32 builds,
    if a bad precision reaches the library, or if an f32 law's missing count-reference
    symbol is not named."""
    law, builtin, extra = LAWS["pid"]
    ours = external(library, law, builtin, *extra)
    with pytest.raises(niasa.ParameterError) as f64_law:
        niasa.simulate(STAGE, ours, MOVE, 0.01, controller_precision="f32")
    assert f64_law.value.parameter == "controller_precision"
    assert 'precision="f32"' in str(f64_law.value)
    with pytest.raises(niasa.ParameterError) as bad:
        niasa.ExternalController(str(library), "niasa_pid_f32", b"", 64, precision="f16")  # type: ignore[arg-type]
    assert bad.value.parameter == "precision"
    with pytest.raises(niasa.ParameterError) as missing:
        niasa.ExternalController(str(library), "niasa_pid", b"", 64, precision="f32")
    assert missing.value.parameter == "prefix"
    assert "niasa_pid_update_counts" in str(missing.value)


def test_own_library_in_a_paired_campaign(library: Path) -> None:
    """Fails if a campaign's lanes share one external state buffer or an external law's chain
    differs from the built-in one's (every step's metrics equal, exactly)."""
    law, builtin, extra = LAWS["pid_niasa"]
    controllers = {"builtin": builtin, "external": external(library, law, builtin, *extra)}
    res = niasa.campaign(
        STAGE,
        controllers,
        MOVE,
        niasa.StepPattern(1, 1, 4),
        tolerances=[10e-9, 3e-9],
        record=0.6,
        progress=False,
        workers=1,
    )
    steps = res.steps
    cols = [c for c in steps.columns if c != "controller"]
    a = steps[steps.controller == "builtin"][cols].reset_index(drop=True)
    b = steps[steps.controller == "external"][cols].reset_index(drop=True)
    assert len(a) == 8
    assert np.isfinite(res.settling("builtin")).any()

    pd.testing.assert_frame_equal(a, b, check_exact=True)


def test_missing_symbol_is_a_parameter_error(library: Path) -> None:
    """Fails if an unknown prefix reaches ctypes' AttributeError (or a crash) instead of a
    ParameterError naming ``prefix``."""
    with pytest.raises(niasa.ParameterError) as e:
        niasa.ExternalController(str(library), "niasa_nothing_f64", b"", state_size=64)
    assert e.value.parameter == "prefix"
    assert "niasa_nothing_f64_update" in str(e.value)
    with pytest.raises(niasa.ParameterError) as e:
        niasa.ExternalController(str(library), "niasa_pid_f64", b"", state_size=None)
    assert e.value.parameter == "state_size"
    with pytest.raises(niasa.ParameterError) as e:
        niasa.ExternalController(str(library), "niasa_pid_f64", b"", state_size=4097)
    assert e.value.parameter == "state_size"
    assert "1 to 4096 bytes" in str(e.value)


def test_failed_reset_and_non_finite_command_are_errors(library: Path) -> None:
    """Fails if a reset's non-zero status or a NaN command (here from a plain-Python ctypes
    callback) runs on silently or crashes instead of raising an error that says so."""
    no_params = niasa.ExternalController(str(library), "niasa_pid_f64", b"", state_size=64)
    with pytest.raises(niasa.ParameterError) as e:
        niasa.simulate(STAGE, no_params, MOVE, 0.01)
    assert e.value.parameter == "reset"
    assert "status -1" in str(e.value)
    nan = _UPDATE(lambda *args: float("nan"))
    ours = niasa.ExternalController.from_cfunc(nan, state_size=8)
    with pytest.raises(niasa.DivergenceError) as d:
        niasa.simulate(STAGE, ours, MOVE, 0.01)
    assert "command is not finite" in str(d.value)


def numba_pid(stage: niasa.Stage, pid: niasa.Pid) -> niasa.ExternalController:
    """``pid`` as a numba cfunc law, in pid.rs's operation order (needs numba)."""
    import numba
    from niasa.export import export
    from numba import carray, types

    # pid.rs's per-sample constants, as the drive gets them (niasa-core's exp for the pole).
    c = export(pid, stage)["coefficients"]
    names = ("kp", "ki_t", "kd_gain", "alpha", "kvff", "kaff", "limit")
    coefficients = np.array([c[n] for n in names], dtype=np.float64)
    res = stage.encoder_resolution
    args = (types.voidptr, types.voidptr, types.float64, types.int64, types.float64, types.float64)

    @numba.cfunc(types.float64(*args), nopython=True)
    def update(params, state, reference, counts, vff, aff):  # type: ignore[no-untyped-def]
        p = carray(params, 7, dtype=np.float64)
        s = carray(state, 3, dtype=np.float64)  # integral, derivative, previous error
        e = reference - counts * res
        s[0] = min(max(s[0] + p[1] * e, -p[6]), p[6])
        s[1] = p[3] * s[1] + p[2] * (e - s[2])
        s[2] = e
        return p[0] * e + s[0] + s[1] + p[4] * vff + p[5] * aff

    @numba.cfunc(types.int32(*args), nopython=True)
    def reset(params, state, reference, counts, integral, friction_model):  # type: ignore[no-untyped-def]
        p = carray(params, 7, dtype=np.float64)
        s = carray(state, 3, dtype=np.float64)
        s[0] = min(max(integral, -p[6]), p[6])
        s[1] = 0.0
        s[2] = reference - counts * res
        return 0

    return niasa.ExternalController.from_cfunc(
        update, reset, coefficients.tobytes(), state_size=24, pid=pid
    )


def test_own_library_on_a_dask_process_cluster(library: Path) -> None:
    """Fails if an external law cannot be sent to a worker process (pickling it must carry
    the library path, prefix and parameters, not this process's addresses, which would crash
    or mislead the worker) or if its chains there differ from the thread pool's by a bit; and
    if a cfunc law is sent anyway instead of refused by name (skipped without the `dask`
    extra)."""
    distributed = pytest.importorskip("dask.distributed")
    law, builtin, extra = LAWS["pid_niasa"]
    ours = external(library, law, builtin, *extra)
    back = pickle.loads(pickle.dumps(ours))
    assert back.library == ours.library and back.params == ours.params
    args = (STAGE, {"external": ours}, MOVE, niasa.StepPattern(1, 1, 2))
    kwargs = dict(tolerances=[10e-9, 3e-9], record=0.6, progress=False)
    threads = niasa.campaign(*args, workers=1, **kwargs)
    with distributed.Client(
        processes=True, n_workers=1, threads_per_worker=1, dashboard_address=None
    ) as client:
        remote = niasa.campaign(*args, executor=client, **kwargs)
        pids = client.run(os.getpid)
    assert os.getpid() not in pids.values()
    pd.testing.assert_frame_equal(threads.steps, remote.steps, check_exact=True)
    here = niasa.ExternalController.from_cfunc(ours.to_dict()["update"], state_size=STATE_SIZE)
    with pytest.raises(niasa.ParameterError) as refused:
        pickle.dumps(here)
    assert refused.value.parameter == "controller"


def test_numba_cfunc_pid_reproduces_the_builtin_pid() -> None:
    """Fails if the cfunc path (addresses, argument order, state buffer, reset) differs from
    the built-in Pid's arithmetic by a bit."""
    pytest.importorskip("numba", reason="numba is not installed (the `numba` extra)")
    pid = tunings.factory(STAGE)
    ours = numba_pid(STAGE, pid)
    a = niasa.simulate(STAGE, pid, MOVE, DURATION, seed=5)
    b = niasa.simulate(STAGE, ours, MOVE, DURATION, seed=5)
    assert np.any(a.control != 0.0)
    assert same_bits(a.control, b.control)
    assert same_bits(a.position, b.position)
    relabelled = ours.replace(name="numba PID")
    assert relabelled.name == "numba PID"
    c = niasa.simulate(STAGE, relabelled, MOVE, DURATION, seed=5)
    assert same_bits(a.control, c.control)


def test_own_library_in_a_shootout_and_a_tuning(library: Path) -> None:
    """Fails if the shoot-out (every plant) or the tuner cannot run an external law like a
    built-in one: the shoot-out's steps equal the built-in law's exactly, and the tuner's
    history holds a finite score per trial."""
    law, builtin, extra = LAWS["pid_niasa"]
    plants = {"dahl": STAGE.friction, "slip": niasa.MaxwellSlip.matching(STAGE.friction)}
    res = niasa.shootout(
        STAGE,
        {"builtin": builtin, "external": external(library, law, builtin, *extra)},
        MOVE,
        plants,
        niasa.StepPattern(1, 1, 2),
        tolerances=[10e-9],
        record=0.6,
        progress=False,
        workers=1,
    )
    for plant in plants:
        steps = res.results[plant].steps
        cols = [c for c in steps.columns if c != "controller"]
        a = steps[steps.controller == "builtin"][cols].reset_index(drop=True)
        b = steps[steps.controller == "external"][cols].reset_index(drop=True)
        assert len(a) == 4
        pd.testing.assert_frame_equal(a, b, check_exact=True)

    def build(gain: float) -> tuple[niasa.Stage, niasa.ExternalController]:
        pid = builtin.pid.replace(kp=gain * builtin.pid.kp)
        return STAGE, external(library, "pid", pid)

    tuned = niasa.tune(
        build,
        {"gain": (0.8, 1.2)},
        MOVE,
        niasa.StepPattern(1, 1, 2),
        budget=2,
        constraints=(),
        validate=False,
        record=0.6,
        progress=False,
        workers=1,
    )
    assert len(tuned.history) == 2
    assert np.isfinite(tuned.history["value"]).all()
