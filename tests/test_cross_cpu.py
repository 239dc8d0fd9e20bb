"""The same bits on another CPU: the core's digests on x86-64 and on aarch64 (under qemu-user).

`crates/niasa-core/examples/digests.rs` prints one digest per fixed simulation (every recorded
signal's bit pattern; the cases call every transcendental of the loop: the friction decays, the
filter poles, a non-unit Dahl shape, the dither's sine, the noise sampler). This test builds it
for the host and cross-builds it for `aarch64-unknown-linux-gnu` (the target and its linker are
installed by `scripts/setup.sh test`), runs the second under `qemu-aarch64`, and compares. On
the host it also runs the binary with glibc told to use its non-FMA code paths (what a CPU
without FMA gets), the case the project's own exponential exists for.

Each check skips, saying which, only where what it needs is missing (the aarch64 target, the
cross linker or qemu-user; an x86-64 CPU with FMA and glibc's tunables).
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
TARGET = "aarch64-unknown-linux-gnu"
LINKER = "aarch64-linux-gnu-gcc"
SYSROOT = Path("/usr/aarch64-linux-gnu")


def _missing() -> str | None:
    if shutil.which("cargo") is None:
        return "no cargo"
    if shutil.which(LINKER) is None:
        return f"no cross linker {LINKER} (Debian: gcc-aarch64-linux-gnu)"
    if shutil.which("qemu-aarch64") is None:
        return "no qemu-aarch64 (Debian: qemu-user)"
    if not SYSROOT.is_dir():
        return f"no aarch64 C library at {SYSROOT} (Debian: libc6-dev-arm64-cross)"
    out = subprocess.run(
        ["rustup", "target", "list", "--installed"], capture_output=True, text=True, check=False
    )
    if TARGET not in out.stdout.split():
        return f"the Rust target {TARGET} is not installed (rustup target add {TARGET})"
    return None


def _digests(cmd: list[str], env: dict[str, str]) -> list[str]:
    out = subprocess.run(cmd, cwd=ROOT, env=env, capture_output=True, text=True, check=True)
    lines = out.stdout.split("\n")
    assert len([line for line in lines if line]) == 5, lines
    return lines


def _build(env: dict[str, str], *target: str) -> None:
    build = ["cargo", "build", "--quiet", "-p", "niasa-core", "--example", "digests", *target]
    subprocess.run(build, cwd=ROOT, env=env, check=True)


HOST = ROOT / "target/debug/examples/digests"


@pytest.mark.slow
def test_host_bits_do_not_depend_on_the_cpus_fma() -> None:
    """Fails if the loop calls glibc's exp, sin or pow: glibc picks an FMA or a non-FMA variant
    by CPU, and `GLIBC_TUNABLES=glibc.cpu.hwcaps=-AVX2,-FMA` makes this CPU take the other one
    (it changes math.exp's result for some arguments here: checked first, else the test skips)."""
    if shutil.which("cargo") is None:
        pytest.skip("no cargo")
    flags = Path("/proc/cpuinfo").read_text() if Path("/proc/cpuinfo").exists() else ""
    if " fma " not in flags:
        pytest.skip("the CPU has no FMA: glibc has no second variant to compare with")
    probe = "import math; print(hash(tuple(math.exp(-x / 997.0) for x in range(40000))))"
    plain = dict(os.environ)
    no_fma = {**plain, "GLIBC_TUNABLES": "glibc.cpu.hwcaps=-AVX2,-FMA"}
    run = [sys.executable, "-c", probe]
    a = subprocess.run(run, env=plain, capture_output=True, text=True, check=True).stdout
    b = subprocess.run(run, env=no_fma, capture_output=True, text=True, check=True).stdout
    if a == b:
        pytest.skip("glibc's tunables do not switch its exp variant here")
    _build(plain)
    assert _digests([str(HOST)], no_fma) == _digests([str(HOST)], plain)


@pytest.mark.slow
def test_aarch64_gives_the_same_bits_as_the_host() -> None:
    """Fails if any transcendental of the core comes from a CPU-dependent library (glibc's
    exp/sin/pow pick FMA variants by CPU, and aarch64 always fuses): the digests would differ."""
    missing = _missing()
    if missing:
        pytest.skip(f"cross-CPU check skipped: {missing}")
    env = {**os.environ, f"CARGO_TARGET_{TARGET.upper().replace('-', '_')}_LINKER": LINKER}
    _build(env)
    _build(env, "--target", TARGET)
    arm = ROOT / f"target/{TARGET}/debug/examples/digests"
    assert _digests(["qemu-aarch64", "-L", str(SYSROOT), str(arm)], env) == _digests(
        [str(HOST)], env
    )


def test_the_extension_imports_no_platform_exp_or_log() -> None:
    """Fails if the built extension links the platform's exp, log or pow (glibc picks an FMA or
    a non-FMA variant of each by CPU): e.g. a sampler or model calling `f64::exp` or `ln`, or
    rand_distr's normal sampler, whose exp and ln go through num-traits to glibc whenever
    another crate of the build turns num-traits' `std` on (nalgebra does). The binding's
    decaying-sine profile imports sin and cos (a test input built before the loop runs)."""
    objdump = shutil.which("objdump")
    if objdump is None:
        pytest.skip("no objdump (Debian: binutils)")
    import niasa._core

    table = subprocess.run(
        [objdump, "-T", niasa._core.__file__], capture_output=True, text=True, check=True
    ).stdout
    imported = {line.split()[-1] for line in table.splitlines() if "*UND*" in line}
    platform = {"exp", "exp2", "exp10", "expm1", "log", "log2", "log10", "log1p", "pow"}
    assert not imported & platform, sorted(imported & platform)
