"""The embedded controller crate against the simulator: a C program linked to niasa-control's
static library (``tests/c/replay.c``) replays the measured positions of a niasa simulation and
gives its controller commands bit for bit (f64), for PID, PID+AFF, PID+NIASA and each ported
compensator; the same replay built for a Cortex-M4F runs under QEMU (``tests/qemu``)."""

from __future__ import annotations

import dataclasses
import json
import os
import shutil
import subprocess
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import niasa
import numpy as np
import pytest
from ffi_build import ffi_artifact, target_dir
from niasa import profiles, tunings
from niasa.control.friction_feedforward import DRIVES, ON_A_DRIVE
from niasa.friction import MODELS
from niasa.metrics import DEFAULT_TOLERANCES, tolerance_label

ROOT = Path(__file__).resolve().parents[1]
HEADER_DIR = ROOT / "crates" / "niasa-control-ffi" / "include"
# What a Rust static library with std needs from the system (rustc --print native-static-libs).
NATIVE_LIBS = ["-lgcc_s", "-lutil", "-lrt", "-lpthread", "-lm", "-ldl", "-lc"]
RESET_MODES = {"every": 0, "dwell": 1, "once_per_move": 2}


@pytest.fixture(scope="module")
def replay(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """tests/c/replay.c compiled by the system C compiler against the release static library."""
    cc = shutil.which("cc")
    assert cc is not None, "the embedded test needs the system C compiler `cc`"
    lib = ffi_artifact("libniasa_control_ffi.a")
    exe = tmp_path_factory.mktemp("replay") / "replay"
    flags = ["-std=gnu11", "-O2", "-Wall", "-Wextra", "-Werror", f"-I{HEADER_DIR}"]
    source = ROOT / "tests" / "c" / "replay.c"
    subprocess.run([cc, *flags, str(source), str(lib), *NATIVE_LIBS, "-o", str(exe)], check=True)
    return exe


@dataclass(frozen=True)
class Record:
    """A simulated move as the controller saw it: references [m], readings [counts],
    reference counts, feedforward inputs [m/s, m/s²], the start reading [counts] and the
    simulator's commands [N]."""

    reference: np.ndarray
    counts: np.ndarray
    reference_counts: np.ndarray
    vff: np.ndarray
    aff: np.ndarray
    start_counts: int
    control: np.ndarray


STAGE = niasa.Stage.als130h()
LUGRE = niasa.LuGre(sigma0=8.66e6, sigma1=4e3, sigma2=0.0, fc=0.64, fs=0.8, vs=1e-3)
GMS = niasa.GeneralizedMaxwellSlip.matching(
    niasa.Dahl(4e6, 0.6), 8, sigma1=300.0, sigma2=0.5, fs_ratio=1.3, attraction=600.0
)
ELASTOPLASTIC = niasa.Elastoplastic(8.66e6, 4e3, 0.0, 0.64, 0.8, 1e-3, 5e-8)
MOVE = profiles.point_to_point(1e-3, 1.0)
DURATION = 0.15  # s


def record(controller: Any) -> Record:
    """Simulates MOVE under ``controller`` (with noise) and recovers the controller's inputs:
    the readings from ``Trace.measured`` and the feedforward from the reference as niasa-core
    forms it (the interval means d samples ahead, d the computational delay)."""
    trace = niasa.simulate(STAGE, controller, MOVE, DURATION, seed=7)
    res = STAGE.encoder_resolution
    counts = np.rint(trace.measured / res).astype(np.int64)
    assert np.array_equal(counts.astype(np.float64) * res, trace.measured)
    n = len(trace.t)
    period = 1.0 / STAGE.sample_rate
    pid = controller if isinstance(controller, niasa.Pid) else controller.pid
    if pid.feedforward_timing == "interval":
        d = STAGE.delay_samples
        t = np.arange(n + d + 1, dtype=np.float64) * (1.0 / STAGE.sample_rate)
        p, v, _ = MOVE.sample(t)
        vff = (p[d + 1 : n + d + 1] - p[d : n + d]) / period
        aff = (v[d + 1 : n + d + 1] - v[d : n + d]) / period
    else:
        _, vff, aff = MOVE.sample(trace.t)
    start = int(np.rint(trace.reference[0] * (1.0 / res)))
    ref_counts = np.rint(trace.reference / res).astype(np.int64)
    return Record(trace.reference, counts, ref_counts, vff, aff, start, trace.control)


def law_and_args(c: Any) -> tuple[str, list[float]]:
    """The C ABI's law name and its _init arguments after the gains and the loop."""
    if isinstance(c, niasa.Pid):
        return "pid", []
    if isinstance(c, niasa.Niasa):
        return "niasa", [c.tau_d, c.sigma_hat, c.fc_hat, c.shape]
    if isinstance(c, niasa.DisturbanceObserver):
        args = [c.mass, c.bandwidth_hz, c.integral, float(c.q_order), float(c.proper)]
        return "disturbance_observer", [*args, float(STAGE.delay_samples)]
    if isinstance(c, niasa.Dither):
        return "dither", [c.amplitude, c.frequency_hz, c.off_band, c.off_hold, c.fade]
    if isinstance(c, niasa.FrictionObserver):
        k, f = c.model.stiffness, c.model.slip_force
        return "friction_observer", [float(len(k)), *k, *f, c.gain]
    if isinstance(c, niasa.FrictionFeedforward):
        # The model's index, the drive, then its _init_<model>'s arguments.
        m = c.model
        head = [float(ON_A_DRIVE.index(m.kind)), float(DRIVES.index(c.drive))]
        if isinstance(m, niasa.Dahl):
            return "friction_feedforward", [*head, m.sigma, m.fc, m.shape]
        if isinstance(m, niasa.LuGre | niasa.Elastoplastic):
            bristles = [*head, m.sigma0, m.sigma1, m.sigma2, m.fc, m.fs, m.vs]
            z_ba = [m.z_ba] if isinstance(m, niasa.Elastoplastic) else []
            return "friction_feedforward", [*bristles, *z_ba]
        k, f = m.stiffness, m.slip_force
        elements = [*head, float(len(k)), *k, *f]
        if isinstance(m, niasa.GeneralizedMaxwellSlip):
            rate_law = [m.sigma1, m.sigma2, m.vs, m.fs_ratio, m.attraction]
            return "friction_feedforward", [*elements, *rate_law]
        return "friction_feedforward", elements
    if isinstance(c, niasa.VariableGainIntegral):
        return "variable_gain", [c.band, c.gain]
    if isinstance(c, niasa.Npid):
        return "npid", [c.band, c.gain]
    if isinstance(c, niasa.Higs):
        return "higs", [c.omega_h, c.k_h, c.band]
    if isinstance(c, niasa.ResetPid):
        return "reset_pid", [c.band, float(RESET_MODES[c.mode]), c.dwell, c.fraction]
    if isinstance(c, niasa.ImpulsiveControl):
        return "impulsive", [c.band, c.pulse_width, c.stiffness, c.rest]
    raise AssertionError(f"no C law for {c!r}")


def _hex(x: float) -> str:
    return format(int(np.float64(x).view(np.uint64)), "x")


def write_input(path: Path, controller: Any, rec: Record) -> None:
    """The replay's input file (format in tests/c/replay.c)."""
    pid = controller if isinstance(controller, niasa.Pid) else controller.pid
    law, args = law_and_args(controller)
    gains = [pid.kp, pid.ki, pid.kd, pid.derivative_cutoff or 0.0, pid.kvff, pid.kaff]
    lp = [1.0 / STAGE.sample_rate, STAGE.force_constant * STAGE.current_limit]
    lp.append(STAGE.encoder_resolution)
    lines = [law, " ".join(map(_hex, gains)), " ".join(map(_hex, lp))]
    lines.append(" ".join([str(len(args)), *map(_hex, args)]))
    r0, rc0 = rec.reference[0], int(rec.reference_counts[0])
    lines.append(f"{_hex(r0)} {rec.start_counts} {rc0} {_hex(0.0)} {_hex(0.0)}")
    lines.append(str(len(rec.counts)))
    for r, c, rc, v, a in zip(
        rec.reference, rec.counts, rec.reference_counts, rec.vff, rec.aff, strict=True
    ):
        lines.append(f"{_hex(r)} {c} {rc} {_hex(v)} {_hex(a)}")
    path.write_text("\n".join(lines) + "\n")


def read_output(path: Path) -> tuple[np.ndarray, np.ndarray]:
    """The replay's commands: f64 bits (metre reference) and f32 bits (count reference)."""
    rows = [line.split() for line in path.read_text().splitlines()]
    u64 = np.array([int(a, 16) for a, _ in rows], dtype=np.uint64)
    u32 = np.array([int(b, 16) for _, b in rows], dtype=np.uint32)
    return u64, u32


def _controllers() -> dict[str, Any]:
    pid = tunings.factory(STAGE)
    aff = tunings.high_performance(STAGE)
    nm = 1e-9
    return {
        "pid": pid,
        "pid_aff": aff,
        "pid_niasa": niasa.Niasa(pid, tau_d=0.01, sigma_hat=4e6, fc_hat=0.6),
        "pid_aff_niasa_shape": niasa.Niasa(aff, tau_d=0.01, sigma_hat=4e6, fc_hat=0.6, shape=1.5),
        "dob_strict": niasa.DisturbanceObserver(pid, STAGE.mass, 150.0, "keep", proper=False),
        "dob_proper": niasa.DisturbanceObserver(pid, STAGE.mass, 150.0, q_order=3),
        "dither": niasa.Dither(pid, 0.05, 700.0, off_band=20 * nm, off_hold=2e-3, fade=4e-3),
        "friction_observer": niasa.FrictionObserver(
            pid, niasa.MaxwellSlip.matching(STAGE.friction), gain=100.0
        ),
        "ff_dahl_measured": niasa.FrictionFeedforward.default(pid, STAGE.friction),
        "ff_dahl_reference": niasa.FrictionFeedforward(
            aff, niasa.Dahl(4e6, 0.6, shape=1.5), drive="reference"
        ),
        "ff_maxwell_slip_measured": niasa.FrictionFeedforward(
            pid, niasa.MaxwellSlip.matching(niasa.Dahl(4e6, 0.6), 8)
        ),
        "ff_maxwell_slip_reference": niasa.FrictionFeedforward(
            aff, niasa.MaxwellSlip.matching(niasa.Dahl(4e6, 0.6), 8), drive="reference"
        ),
        "ff_lugre_measured": niasa.FrictionFeedforward(pid, LUGRE),
        "ff_lugre_reference": niasa.FrictionFeedforward(
            aff, niasa.LuGre(8.66e6, 4e3, 0.5, 0.64, 0.8, 1e-3), drive="reference"
        ),
        "ff_gms_measured": niasa.FrictionFeedforward(pid, GMS),
        "ff_gms_reference": niasa.FrictionFeedforward(aff, GMS, drive="reference"),
        "ff_elastoplastic_measured": niasa.FrictionFeedforward(pid, ELASTOPLASTIC),
        "ff_elastoplastic_reference": niasa.FrictionFeedforward(
            aff, niasa.Elastoplastic(8.66e6, 4e3, 0.5, 0.64, 0.8, 1e-3, 5e-8), drive="reference"
        ),
        "variable_gain": niasa.VariableGainIntegral(pid, band=20 * nm, gain=4.0),
        "npid": niasa.Npid(pid, band=20 * nm, gain=5.0),
        "higs": niasa.Higs(pid, omega_h=pid.ki / (0.5 * pid.kp), k_h=0.5 * pid.kp, band=30 * nm),
        "reset_once": niasa.ResetPid(pid, band=20 * nm, mode="once_per_move", fraction=0.8),
        "reset_dwell": niasa.ResetPid(pid, band=20 * nm, mode="dwell", dwell=2e-3),
        "impulsive": niasa.ImpulsiveControl.default(pid, STAGE.friction, STAGE.mass),
    }


CONTROLLERS = _controllers()


@dataclass(frozen=True)
class Replayed:
    """A controller's record and the host C replay of it: commands as f64 and f32 bits and the
    parameter structs `_init` filled (hex bytes, f64 then f32)."""

    controller: Any
    rec: Record
    u64: np.ndarray
    u32: np.ndarray
    params: list[str]


@pytest.fixture(scope="module")
def replayed(replay: Path, tmp_path_factory: pytest.TempPathFactory) -> dict[str, Replayed]:
    """Every controller simulated and replayed once by the C program."""
    out: dict[str, Replayed] = {}
    for name, controller in CONTROLLERS.items():
        d = tmp_path_factory.mktemp(name)
        rec = record(controller)
        write_input(d / "in.txt", controller, rec)
        args = [str(replay), str(d / "in.txt"), str(d / "out.txt"), str(d / "params.txt")]
        subprocess.run(args, check=True)
        u64, u32 = read_output(d / "out.txt")
        params = (d / "params.txt").read_text().split()
        out[name] = Replayed(controller, rec, u64, u32, params)
    return out


def _first_difference(got: np.ndarray, expected: np.ndarray) -> str:
    differ = np.flatnonzero(got != expected)
    if differ.size == 0:
        return ""
    k = differ[0]
    return f"{differ.size} of {got.size} differ, first at sample {k}: {got[k]:x} vs {expected[k]:x}"


@pytest.mark.parametrize("name", sorted(CONTROLLERS))
def test_c_replay_gives_the_simulators_commands_bit_for_bit(
    name: str, replayed: dict[str, Replayed]
) -> None:
    """Fails if the C ABI's f64 law differs from niasa-core's controller in any bit of any
    command over a noisy simulated move (operation order, the count-to-metre conversion, the
    feedforward, the exponential), or if its f32 build (error formed in counts) strays more
    than 1 % of the peak command from it."""
    r = replayed[name]
    expected = r.rec.control.view(np.uint64)
    assert not _first_difference(r.u64, expected), _first_difference(r.u64, expected)
    f32 = r.u32.view(np.float32).astype(np.float64)
    peak = np.max(np.abs(r.rec.control))
    assert np.max(np.abs(f32 - r.rec.control)) <= 0.01 * peak
    if not isinstance(r.controller, niasa.Pid):
        # The record exercises the law: its commands are not its base PID's.
        base = niasa.simulate(STAGE, r.controller.pid, MOVE, DURATION, seed=7).control
        assert np.any(base != r.rec.control)


TARGET = "thumbv7em-none-eabihf"
QEMU_MACHINE = ["-machine", "mps2-an386", "-cpu", "cortex-m4", "-nographic", "-monitor", "none"]
SEMIHOSTING = ["-semihosting-config", "enable=on,target=native"]
QEMU_DIR = ROOT / "tests" / "qemu"


def _qemu_input(path: Path, replayed: dict[str, Replayed]) -> list[str]:
    """tests/qemu's input (format in tests/qemu/src/replay.rs): every case, in order."""
    lines = []
    for r in replayed.values():
        rec = r.rec
        lines += [law_and_args(r.controller)[0], *r.params]
        r0, rc0 = rec.reference[0], int(rec.reference_counts[0])
        lines.append(f"{_hex(r0)} {rec.start_counts} {rc0} {_hex(0.0)} {_hex(0.0)}")
        lines.append(str(len(rec.counts)))
        for x, c, rc, v, a in zip(
            rec.reference, rec.counts, rec.reference_counts, rec.vff, rec.aff, strict=True
        ):
            lines.append(f"{_hex(x)} {c} {rc} {_hex(v)} {_hex(a)}")
    path.write_text("\n".join(lines) + "\n")
    return list(replayed)


def _split(stdout: str, replayed: dict[str, Replayed]) -> dict[str, tuple[np.ndarray, ...]]:
    rows = [line.split() for line in stdout.splitlines()]
    out, k = {}, 0
    for name, r in replayed.items():
        n = len(r.rec.counts)
        chunk = rows[k : k + n]
        k += n
        out[name] = (
            np.array([int(a, 16) for a, _ in chunk], dtype=np.uint64),
            np.array([int(b, 16) for _, b in chunk], dtype=np.uint32),
        )
    assert k == len(rows), f"{len(rows)} output lines for {k} samples"
    return out


def _host_triple() -> str:
    vv = subprocess.run(["rustc", "-vV"], check=True, capture_output=True, text=True).stdout
    return next(line.split()[1] for line in vv.splitlines() if line.startswith("host:"))


def test_cortex_m4f_under_qemu_gives_the_hosts_bits(
    replayed: dict[str, Replayed], tmp_path: Path
) -> None:
    """Fails if the laws built for thumbv7em-none-eabihf (f32 on the M4's FPU, f64 in software)
    and run under QEMU's mps2-an386 give any bit other than the same no_std code on the host,
    or if the f32 commands differ from the host C ABI's, or if any law differs in f64 from the
    simulator (the coefficients are the host's, as a drive loads exported ones; the simulator
    and the firmware share the project's exponential and libm's sin and pow, so NIASA and the
    dither are no exception)."""
    installed = subprocess.run(
        ["rustup", "target", "list", "--installed"], capture_output=True, text=True
    ).stdout.split()
    if TARGET not in installed:
        pytest.skip(f"the {TARGET} target is not installed (scripts/setup.sh test adds it)")
    qemu = shutil.which("qemu-system-arm")
    if qemu is None:
        pytest.skip("qemu-system-arm is not installed (scripts/setup.sh test installs it)")
    _qemu_input(tmp_path / "in.txt", replayed)
    qemu_dir = target_dir() / "qemu"
    env = {**os.environ, "NIASA_REPLAY_INPUT": str(tmp_path / "in.txt")}
    build = ["cargo", "build", "--release", "--quiet", "--target-dir", str(qemu_dir)]
    subprocess.run([*build, "--target", TARGET], cwd=QEMU_DIR, env=env, check=True)
    host = _host_triple()
    subprocess.run([*build, "--target", host], cwd=QEMU_DIR, check=True)
    elf = qemu_dir / TARGET / "release" / "niasa-control-qemu"
    run = subprocess.run(
        [qemu, *QEMU_MACHINE, *SEMIHOSTING, "-kernel", str(elf)],
        capture_output=True,
        text=True,
        timeout=600,
        check=True,
    )
    on_host = subprocess.run(
        [str(qemu_dir / host / "release" / "niasa-control-qemu"), str(tmp_path / "in.txt")],
        capture_output=True,
        text=True,
        check=True,
    )
    m4, pc = _split(run.stdout, replayed), _split(on_host.stdout, replayed)
    for name, r in replayed.items():
        (m64, m32), (h64, h32) = m4[name], pc[name]
        assert not _first_difference(m32, h32), f"{name} f32: " + _first_difference(m32, h32)
        assert not _first_difference(m64, h64), f"{name} f64: " + _first_difference(m64, h64)
        assert not _first_difference(m32, r.u32), f"{name} f32 vs C: " + _first_difference(
            m32, r.u32
        )
        expected = r.rec.control.view(np.uint64)
        assert not _first_difference(m64, expected), f"{name} f64 vs simulator: " + (
            _first_difference(m64, expected)
        )


def _field_paths(fields: dict[str, Any], prefix: str = "") -> list[str]:
    paths = []
    for k, v in fields.items():
        paths += _field_paths(v, f"{prefix}{k}.") if isinstance(v, dict) else [prefix + k]
    return paths


def _c_double(x: float) -> str:
    return float(x).hex()


def test_exported_c_initialiser_is_the_c_abis_init(replay: Path, tmp_path: Path) -> None:
    """Fails if a field of niasa.export's C initialiser differs in any bit from what the C
    ABI's ``_init`` computes from the same gains (a coefficient formed in another order, a
    field missing or out of order, a bad f32 rounding), for every law and both precisions; and
    if the JSON form is not JSON."""
    from niasa.export import c_header, export

    cc = shutil.which("cc")
    assert cc is not None
    includes, body = [], []
    for name, controller in CONTROLLERS.items():
        law, args = law_and_args(controller)
        pid = controller if isinstance(controller, niasa.Pid) else controller.pid
        gains = [pid.kp, pid.ki, pid.kd, pid.derivative_cutoff or 0.0, pid.kvff, pid.kaff]
        lp = [1.0 / STAGE.sample_rate, STAGE.force_constant * STAGE.current_limit]
        lp.append(STAGE.encoder_resolution)
        c_args = [_c_double(a) for a in args]
        if law == "reset_pid":
            c_args[1] = f"{int(args[1])}u"
        if law == "friction_observer":
            m = int(args[0])
            k, f = c_args[1 : 1 + m], c_args[1 + m : 1 + 2 * m]
            arrays = [f"(const double[]){{{', '.join(x)}}}" for x in (k, f)]
            c_args = [*arrays, f"{m}u", c_args[1 + 2 * m]]
        init = ""
        if law == "friction_feedforward":
            init = "_" + ("dahl", "maxwell_slip", "lugre", "gms", "elastoplastic")[int(args[0])]
            c_args = [f"{int(args[1])}u", *c_args[2:]]
            if init in ("_maxwell_slip", "_gms"):
                m = int(args[2])
                k, f = c_args[2 : 2 + m], c_args[2 + m : 2 + 2 * m]
                arrays = [f"(const double[]){{{', '.join(x)}}}" for x in (k, f)]
                c_args = [c_args[0], *arrays, f"{m}u", *c_args[2 + 2 * m :]]
        if law == "disturbance_observer":
            c_args[3:] = [f"{int(args[3])}u", "true" if args[4] else "false", f"{int(args[5])}u"]
        for precision in ("f64", "f32"):
            exported = export(controller, STAGE, precision=precision)
            json.loads(json.dumps(exported))
            var = f"exported_{name}_{precision}"
            (tmp_path / f"{var}.h").write_text(c_header(exported, var))
            includes.append(f'#include "{var}.h"')
            checks = "\n".join(
                f"    if (memcmp(&q.{f}, &{var}.{f}, sizeof q.{f}))"
                f' {{ puts("{var}.{f}"); bad = 1; }}'
                for f in _field_paths(exported["coefficients"])
            )
            init_args = "".join(", " + a for a in c_args)
            body.append(
                "  {\n"
                f"    NiasaPidGains g = {{{', '.join(map(_c_double, gains))}}};\n"
                f"    NiasaLoop lp = {{{', '.join(map(_c_double, lp))}}};\n"
                f"    niasa_{law}_{precision}_params q;\n"
                f"    memset(&q, 0, sizeof q);\n"
                f"    if (niasa_{law}_{precision}_init{init}(&q, &g, &lp{init_args})) return 2;\n"
                f"{checks}\n"
                "  }"
            )
    source = tmp_path / "check.c"
    source.write_text(
        "#include <stdio.h>\n#include <string.h>\n"
        + "\n".join(includes)
        + "\nint main(void) {\n  int bad = 0;\n"
        + "\n".join(body)
        + "\n  return bad;\n}\n"
    )
    lib = ffi_artifact("libniasa_control_ffi.a")
    exe = tmp_path / "check"
    flags = ["-std=gnu11", "-Wall", "-Werror", f"-I{HEADER_DIR}", f"-I{tmp_path}"]
    subprocess.run([cc, *flags, str(source), str(lib), *NATIVE_LIBS, "-o", str(exe)], check=True)
    run = subprocess.run([str(exe)], capture_output=True, text=True)
    assert run.returncode == 0, "fields differ from _init: " + run.stdout


def test_export_command_writes_the_header_and_the_json(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """Fails if ``niasa export`` writes anything but niasa.export's header (C) or dict (JSON)
    for the controller it is given, or accepts a law niasa-control does not hold."""
    from niasa.cli import main
    from niasa.export import c_header, export

    pid = tunings.factory(STAGE)
    assert main(["export", "--controller", "pid", "--out", str(tmp_path / "p.h")]) == 0
    assert (tmp_path / "p.h").read_text() == c_header(export(pid, STAGE, "f32"), "niasa_params")
    args = ["export", "--controller", "pid", "--precision", "f64", "--format", "json"]
    capsys.readouterr()
    assert main(args) == 0
    assert json.loads(capsys.readouterr().out) == export(pid, STAGE, "f64")
    snap = dataclasses.replace(pid, ksff=1e-9)
    snap.save(tmp_path / "snap.toml")
    assert main(["export", "--controller", str(tmp_path / "snap.toml")]) == 2
    assert "ksff" in capsys.readouterr().err


def test_export_holds_each_law_niasa_control_holds() -> None:
    """Fails if export takes what niasa-control does not hold (an object of no law), refuses
    friction feedforward of a model of the family (or a model is added without a port), if its
    message leaves out a law it holds (each class gives its own fields,
    ``_c_abi``), or if an impulsive pulse shorter than half the stage's period is exported (the
    C ABI's ``_init`` refuses a pulse of no sample)."""
    from niasa.export import export

    pid = tunings.factory(STAGE)
    with pytest.raises(niasa.ParameterError) as unheld:
        export(object(), STAGE)
    assert unheld.value.parameter == "controller"
    held = str(unheld.value).split(" has ", 1)[1]
    for name in ("Pid", "Niasa", "ResetPid", "ImpulsiveControl", "FrictionFeedforward"):
        assert name in held
    assert "ExternalController" not in held
    # Friction feedforward of every friction model of the family, each as its C ABI model.
    assert set(ON_A_DRIVE) == {cls.kind for cls in MODELS}
    for model in (
        STAGE.friction,
        niasa.MaxwellSlip.matching(STAGE.friction),
        LUGRE,
        GMS,
        ELASTOPLASTIC,
    ):
        coefficients = export(niasa.FrictionFeedforward(pid, model), STAGE)["coefficients"]
        assert coefficients["model"] == ON_A_DRIVE.index(model.kind)
    period = 1.0 / STAGE.sample_rate
    short = niasa.ImpulsiveControl(pid, band=2e-8, pulse_width=0.4 * period, stiffness=1e6)
    with pytest.raises(niasa.ParameterError) as bad:
        export(short, STAGE)
    assert bad.value.parameter == "pulse_width"


@pytest.mark.parametrize(
    ("field", "law"),
    [
        ("off_hold", lambda pid, t: niasa.Dither(pid, 0.1, 1000.0, off_hold=t)),
        ("fade", lambda pid, t: niasa.Dither(pid, 0.1, 1000.0, fade=t)),
        ("pulse_width", lambda pid, t: niasa.ImpulsiveControl(pid, 2e-8, t, 1e6)),
        ("rest", lambda pid, t: niasa.ImpulsiveControl(pid, 2e-8, 1e-3, 1e6, rest=t)),
        ("dwell", lambda pid, t: niasa.ResetPid(pid, 1e-8, "dwell", dwell=t)),
    ],
)
def test_a_duration_beyond_a_uint32_count_is_refused_by_name(field: str, law: Any) -> None:
    """Fails if export writes a duration of more than 2^32 − 1 control samples into the C
    struct's ``uint32_t`` count (it would wrap on the drive), or if the loop's refusal of it
    names the parameter without its value (it said ``= NaN s``)."""
    from niasa.export import export

    controller = law(tunings.factory(STAGE), 1e6)  # 8e9 samples at 8 kHz
    with pytest.raises(niasa.ParameterError) as exported:
        export(controller, STAGE, "f32")
    with pytest.raises(niasa.ParameterError) as simulated:
        niasa.simulate(STAGE, controller, MOVE, 0.01)
    for refused in (exported.value, simulated.value):
        assert refused.parameter == field
        text = str(refused)
        assert f"invalid {field} = 1000000" in text and "NaN" not in text, text
    assert export(law(tunings.factory(STAGE), 1e-3), STAGE)["coefficients"]


# The f32 build in the loop (simulate(..., controller_precision="f32")). Measured on this move
# (seed 7): position within 1.1e-10 m (PID) and 3.3e-10 m (PID+NIASA) of f64, command within
# 2.8e-4 N and 3.2e-3 N (peak 3.6 N); the bounds below leave a margin of 6x and 10x. Friction
# feedforward (Dahl, measured drive; Maxwell-slip, reference drive): 9.5e-10 m and 1.2e-10 m,
# 3.0e-3 N and 2.4e-3 N (peaks 3.4 and 2.7 N): margins of 2.1x and 17x in position, 11x in
# command. LuGre, GMS and elastoplastic on the reference drive: 1.3e-10, 1.4e-10 and
# 1.7e-10 m, 2.5e-3, 3.5e-3 and 2.4e-3 N (peaks 3.0, 2.7 and 3.6 N): margins of 15x, 14x and
# 12x in position, 12x, 7.6x and 15x in command. Those three on the measured drive are not
# here: it is positive position feedback of the model's stiffness (sigma1 > kd adds negative
# damping), the f64 loop itself does not settle (LuGre: 675 nm of error after 0.25 s; GMS and
# elastoplastic: 376 and 512 nm at the end of the move), and any difference, f32's included,
# grows along the trajectory (LuGre 3.8e-9 m at 0.15 s, 1.1e-8 m at 0.3 s; GMS 2.5e-9 m;
# elastoplastic 1.5e-6 m); their f32 commands are checked against the C and QEMU replays of the
# same record instead. At 1 mm
# an f32 error in metres (ulp 1.2e-10 m) would stay inside them too: the integer-count form
# itself is checked by crates/niasa-control-ffi/tests/against_core.rs.
F32_POSITION_BOUND = 2e-9
"""Largest |position(f32) - position(f64)| allowed on the 1 mm move [m]."""


@pytest.mark.parametrize(
    "name",
    [
        "pid",
        "pid_niasa",
        "ff_dahl_measured",
        "ff_maxwell_slip_reference",
        "ff_lugre_reference",
        "ff_gms_reference",
        "ff_elastoplastic_reference",
    ],
)
def test_f32_controller_in_the_loop_stays_near_f64(name: str) -> None:
    """Fails if ``controller_precision="f32"`` does not take the f32 path (the trace equal to
    f64 bit for bit), or if the f32 law's trace leaves f64's by more than
    ``F32_POSITION_BOUND`` (e.g. an error formed in f32 metres instead of integer counts, a
    feedforward or integral lost in the widening back to f64)."""
    controller = _controllers()[name]
    t64 = niasa.simulate(STAGE, controller, MOVE, DURATION, seed=7)
    t32 = niasa.simulate(STAGE, controller, MOVE, DURATION, seed=7, controller_precision="f32")
    assert not np.array_equal(t32.control, t64.control)
    dx = np.abs(t32.position - t64.position)
    assert dx.max() < F32_POSITION_BOUND, f"{name}: {dx.max():.3e} m"
    # The command follows f64's through the move (a few per mille of its peak).
    du = np.abs(t32.control - t64.control)
    assert du.max() < 0.01 * np.abs(t64.control).max(), f"{name}: {du.max():.3e} N"


def test_f32_controller_precision_errors_name_it() -> None:
    """Fails if a bad precision or a stage without an encoder (f32 reads counts) reaches the
    loop, or is reported without naming ``controller_precision``."""
    pid = tunings.factory(STAGE)
    with pytest.raises(niasa.ParameterError) as bad:
        niasa.simulate(STAGE, pid, MOVE, 0.01, controller_precision="f16")
    assert bad.value.parameter == "controller_precision"
    no_encoder = STAGE.replace(encoder_resolution=0.0)
    niasa.simulate(no_encoder, pid, MOVE, 0.01)  # f64 runs without an encoder
    with pytest.raises(niasa.ParameterError) as missing:
        niasa.simulate(no_encoder, pid, MOVE, 0.01, controller_precision="f32")
    assert missing.value.parameter == "controller_precision"


def f32_against_f64(passes: int = 10, record: float = 1.0, traces: int = 10) -> dict[str, Any]:
    """A paired campaign of PID+NIASA in each precision on the default stage (``passes`` × 10
    steps of 1 mm, the same steps, friction draws and noise for both): the restricted mean
    settling time [s] per tolerance (a step that never settles counts at the record, and is
    counted) and the unsettled counts of each, and the largest command difference [N] over
    ``traces`` paired ``simulate`` runs of one move (campaigns record no command trace)."""
    controller = _controllers()["pid_niasa"]
    tols = np.asarray(DEFAULT_TOLERANCES)
    out: dict[str, Any] = {"tolerances": tols}
    for precision in ("f64", "f32"):
        res = niasa.campaign(
            STAGE,
            {"PID+NIASA": controller},
            MOVE,
            niasa.StepPattern(5, 5, passes),
            record=record,
            progress=False,
            controller_precision=precision,
        )
        summ = res.summary().loc["PID+NIASA"]
        out[f"mean_{precision}"] = summ["mean"].to_numpy(dtype=np.float64)
        out[f"unsettled_{precision}"] = summ["unsettled"].to_numpy()
        out[f"steps_{precision}"] = res.steps
    out["largest_command_difference"] = max(
        float(
            np.abs(
                niasa.simulate(STAGE, controller, MOVE, DURATION, seed=k).control
                - niasa.simulate(
                    STAGE, controller, MOVE, DURATION, seed=k, controller_precision="f32"
                ).control
            ).max()
        )
        for k in range(traces)
    )
    return out


def test_f32_campaign_settles_like_f64() -> None:
    """Fails if ``campaign(controller_precision="f32")`` does not run the f32 build (its steps
    equal f64's bit for bit), changes how many steps settle, or moves PID+NIASA's mean settling
    time over a 5000-step paired campaign at any of the paper's tolerances by more than 1 %
    (censored steps counted at the record). 5000 steps, not 100: one count of difference makes
    the two trajectories diverge at the quantisation level, so steps differ individually by up
    to ~0.2 s and 100 steps resolve only ~6 % (measured at 100 steps, 10 nm: −6.0 %, 2.5
    standard errors; at 5000 steps every tolerance within 0.26 %, the standard error of the
    paired difference ≤ 0.30 %, so 1 % is at least 3.3 of them)."""
    r = f32_against_f64(passes=500)
    a, b = r["steps_f64"], r["steps_f32"]
    assert not b.equals(a)
    assert np.array_equal(r["unsettled_f32"], r["unsettled_f64"]), r
    for j, tol in enumerate(r["tolerances"]):
        diff = abs(r["mean_f32"][j] - r["mean_f64"][j])
        assert diff <= 0.01 * r["mean_f64"][j], (tolerance_label(tol), diff, r["mean_f64"][j])


def test_f32_campaign_refuses_a_bad_precision_and_says_f32() -> None:
    """Fails if a campaign passes a bad precision to the core unchecked, or if an f32
    campaign's settings (and so its checkpoint fingerprint) do not say it ran in f32."""
    pid = tunings.factory(STAGE)
    pattern = niasa.StepPattern(1, 1, 1)
    with pytest.raises(niasa.ParameterError) as bad:
        niasa.campaign(STAGE, {"PID": pid}, MOVE, pattern, controller_precision="f16")
    assert bad.value.parameter == "controller_precision"
    res = niasa.campaign(STAGE, {"PID": pid}, MOVE, pattern, record=0.6, controller_precision="f32")
    assert res.settings["controller_precision"] == "f32"
    f64 = niasa.campaign(STAGE, {"PID": pid}, MOVE, pattern, record=0.6)
    assert "controller_precision" not in f64.settings
