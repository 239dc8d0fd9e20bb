"""The release wheels (scripts/wheel.sh). The x86-64 manylinux wheel: uploadable tags, glibc 2.17,
stripped, licenses inside, and it installs and simulates in a fresh venv with no Rust toolchain on
PATH; the sdist holds what a build needs. The aarch64 manylinux wheel: installed into an aarch64
CPython under user-mode emulation (qemu-aarch64), it gives every golden digest bit for bit.

Each artefact in dist/ is reused when it is newer than every source file (scripts/wheel.sh ran in
this checkout after the last edit); otherwise, as on a fresh clone, the test builds it, and only
it (a release build: about 1.5 min on 2 cores for x86-64, as long again for aarch64). Installing
into the fresh venv takes numpy, scipy, pandas and tqdm from PyPI, as binary wheels only; the
emulated interpreter comes from scripts/aarch64_python.sh (run by scripts/setup.sh test, or here
when it has not run).
"""

from __future__ import annotations

import io
import json
import os
import re
import shutil
import struct
import subprocess
import sys
import tarfile
import zipfile
from pathlib import Path

import niasa
import pytest
from golden_cases import stored

REPO = Path(__file__).resolve().parents[1]
DIST = REPO / "dist"
MACHINES = {"x86_64": 62, "aarch64": 183}
"""The manylinux wheels' CPUs and their ELF e_machine numbers (EM_X86_64, EM_AARCH64)."""
GLIBC_MAX = (2, 17)
"""The newest glibc symbol version the extension may need (manylinux2014)."""
SOURCES = (
    "crates/**/*.rs",
    "crates/**/Cargo.toml",
    "Cargo.*",
    "pyproject.toml",
    "README.md",
    "LICENSE-*",
)
PYTHON_SOURCES = ("python/niasa/**/*.py", "python/niasa/**/*.pyi")
ARTEFACTS = {
    "manylinux_x86_64": "niasa-*-manylinux*_x86_64.whl",
    "manylinux_aarch64": "niasa-*-manylinux*_aarch64.whl",
    "musllinux_x86_64": "niasa-*-musllinux*_x86_64.whl",
    "sdist": "niasa-*.tar.gz",
}
"""scripts/wheel.sh's artefacts (its arguments) and the names of their files in dist/."""
SIMULATION = (
    "import niasa; s = niasa.Stage.als130h(); "
    "print(niasa.__file__); "
    "print(niasa.simulate(s, niasa.tunings.factory(s), "
    "niasa.profiles.point_to_point(1e-3, 1.0), 0.05).position[-1])"
)

pytestmark = pytest.mark.slow


def _newest_source() -> float:
    patterns = SOURCES + PYTHON_SOURCES + ("scripts/wheel.sh",)
    return max(p.stat().st_mtime for pattern in patterns for p in REPO.glob(pattern))


def _fresh(artefact: str) -> Path | None:
    """The artefact's one file in dist/ if it is newer than every source, else None."""
    found = sorted(DIST.glob(ARTEFACTS[artefact]))
    if len(found) == 1 and found[0].stat().st_mtime > _newest_source():
        return found[0]
    return None


def artefacts(*names: str) -> tuple[Path, ...]:
    """The named artefacts of scripts/wheel.sh (keys of ARTEFACTS), building those that are
    missing or stale (and only those) now."""
    stale = [name for name in names if _fresh(name) is None]
    if stale:
        done = subprocess.run(
            ["bash", str(REPO / "scripts" / "wheel.sh"), *stale],
            capture_output=True,
            text=True,
            timeout=1800,
            check=False,
        )
        assert done.returncode == 0, done.stdout[-3000:] + done.stderr[-3000:]
    found = tuple(_fresh(name) for name in names)
    assert all(found), dict(zip(names, found, strict=True))
    return found  # type: ignore[return-value]


def _elf_sections(data: bytes) -> dict[str, bytes]:
    """Section name -> contents of a 64-bit little-endian ELF file."""
    assert data[:4] == b"\x7fELF" and data[4] == 2 and data[5] == 1, "not an ELF64 LE file"
    shoff = struct.unpack_from("<Q", data, 0x28)[0]
    shentsize, shnum, shstrndx = struct.unpack_from("<HHH", data, 0x3A)
    headers = [struct.unpack_from("<IIQQQQ", data, shoff + i * shentsize) for i in range(shnum)]
    _, _, _, _, names_offset, names_size = headers[shstrndx]
    names = data[names_offset : names_offset + names_size]
    sections = {}
    for name, kind, _, _, offset, size in headers:
        label = names[name : names.index(b"\0", name)].decode()
        sections[label] = b"" if kind == 8 else data[offset : offset + size]  # 8: SHT_NOBITS
    return sections


def _glibc_versions(sections: dict[str, bytes]) -> set[tuple[int, ...]]:
    """The GLIBC_x.y[.z] symbol versions named in the dynamic string table (each of its
    NUL-terminated strings that is one)."""
    found = [
        m.group(1)
        for string in sections[".dynstr"].split(b"\0")
        if (m := re.fullmatch(rb"GLIBC_([0-9]+(?:\.[0-9]+)+)", string))
    ]
    return {tuple(int(part) for part in version.split(b".")) for version in found}


def test_glibc_versions_sees_adjacent_strings():
    """Fails if a version string that directly follows another is skipped (a pattern that
    consumes the NUL between them saw 6 of the extension's 11 versions)."""
    dynstr = b"\0libc.so.6\0GLIBC_2.2.5\0GLIBC_2.3\0GLIBC_2.14\0memcpy\0GLIBC_2.17\0XGLIBC_9.9\0"
    assert _glibc_versions({".dynstr": dynstr}) == {(2, 2, 5), (2, 3), (2, 14), (2, 17)}


@pytest.mark.parametrize("cpu", list(MACHINES))
def test_wheel_tags_glibc_strip_and_licenses(cpu):
    """Fails if a manylinux wheel has other tags than manylinux_2_17 (and its alias
    manylinux2014) for its CPU, holds code for another CPU, needs a glibc newer than 2.17, is
    not stripped, or lacks the licenses and project metadata."""
    (wheel,) = artefacts(f"manylinux_{cpu}")
    with zipfile.ZipFile(wheel) as whl:
        names = whl.namelist()
        info = next(n for n in names if n.endswith(".dist-info/WHEEL"))
        tags = {
            line.split(": ", 1)[1]
            for line in whl.read(info).decode().splitlines()
            if line.startswith("Tag: ")
        }
        (extension,) = [n for n in names if re.fullmatch(r"niasa/_core\.abi3\.so", n)]
        elf = whl.read(extension)
        sections = _elf_sections(elf)
        metadata = whl.read(info.replace("WHEEL", "METADATA")).decode()
    assert f"cp310-abi3-manylinux_2_17_{cpu}" in tags
    assert tags <= {f"cp310-abi3-manylinux_2_17_{cpu}", f"cp310-abi3-manylinux2014_{cpu}"}, tags
    assert wheel.name.endswith(f"-cp310-abi3-manylinux2014_{cpu}.manylinux_2_17_{cpu}.whl")
    assert struct.unpack_from("<H", elf, 0x12)[0] == MACHINES[cpu]

    versions = _glibc_versions(sections)
    assert versions, "no GLIBC symbol version found: the parser is wrong"
    assert max(versions) <= GLIBC_MAX, sorted(versions)
    assert ".symtab" not in sections and not any(s.startswith(".debug") for s in sections)

    for license_file in ("LICENSE-MIT", "LICENSE-APACHE"):
        assert any(n.endswith(f".dist-info/licenses/{license_file}") for n in names)
    assert "License :: OSI Approved :: MIT License" in metadata
    assert "License :: OSI Approved :: Apache Software License" in metadata
    assert "Project-URL: Repository, https://github.com/niasa-dev/niasa" in metadata


def test_sdist_holds_what_a_build_needs():
    (sdist,) = artefacts("sdist")
    with tarfile.open(sdist) as tar:
        names = {name.split("/", 1)[1] for name in tar.getnames() if "/" in name}
        pkg_info = tar.extractfile(next(m for m in tar.getmembers() if m.name.endswith("PKG-INFO")))
        metadata = io.TextIOWrapper(pkg_info, encoding="utf-8").read()
    expected = {
        "LICENSE-MIT",
        "LICENSE-APACHE",
        "README.md",
        "pyproject.toml",
        "Cargo.toml",
        "Cargo.lock",
        "crates/niasa-core/src/lib.rs",
        "crates/niasa-py/src/lib.rs",
        "python/niasa/__init__.py",
        "python/niasa/_core.pyi",
    }
    assert expected <= names, sorted(expected - names)
    assert not any(name.endswith(".so") for name in names)
    assert "Classifier: Topic :: Scientific/Engineering :: Physics" in metadata


def _path_without_rust() -> str:
    """PATH with every directory that holds cargo or rustc left out."""
    keep = [
        d
        for d in os.environ.get("PATH", "/usr/bin:/bin").split(os.pathsep)
        if d and not any(Path(d, tool).exists() for tool in ("cargo", "rustc"))
    ]
    return os.pathsep.join(keep)


def test_wheel_installs_and_simulates_without_rust(tmp_path):
    (wheel,) = artefacts("manylinux_x86_64")
    venv = tmp_path / "venv"
    subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True, timeout=300)
    bindir = venv / "bin"
    env = {
        key: value
        for key, value in os.environ.items()
        if not key.startswith(("PYTHON", "VIRTUAL_ENV", "CARGO", "RUSTUP", "RUSTC", "MATURIN"))
    }
    env["PATH"] = os.pathsep.join([str(bindir), _path_without_rust()])
    env["PIP_DISABLE_PIP_VERSION_CHECK"] = "1"
    assert shutil.which("cargo", path=env["PATH"]) is None
    assert shutil.which("rustc", path=env["PATH"]) is None

    # Binary wheels only: pip may not fall back to building anything from source.
    install = subprocess.run(
        [str(bindir / "python"), "-m", "pip", "install", "--quiet", "--only-binary=:all:", wheel],
        env=env,
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=900,
        check=False,
    )
    assert install.returncode == 0, install.stdout[-3000:] + install.stderr[-3000:]

    # Run outside the checkout, so that python/niasa cannot shadow the installed package.
    run = subprocess.run(
        [str(bindir / "python"), "-c", SIMULATION],
        env=env,
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=300,
        check=False,
    )
    assert run.returncode == 0, run.stderr[-3000:]
    location, position = run.stdout.split()
    assert Path(location).resolve().is_relative_to(venv.resolve())
    # The same run in this process (the package under test, built from the same sources): the
    # move is still under way at 0.05 s, so this checks the physics, not only that a number came.
    stage = niasa.Stage.als130h()
    here = niasa.simulate(
        stage, niasa.tunings.factory(stage), niasa.profiles.point_to_point(1e-3, 1.0), 0.05
    ).position[-1]
    assert float(position) == pytest.approx(here, rel=1e-9, abs=1e-15)


# The aarch64 wheel under user-mode emulation (qemu-aarch64, from Debian's qemu-user), in the
# aarch64 CPython that scripts/aarch64_python.sh prepares (Debian's arm64 python3.11 and the aarch64
# wheels of numpy, scipy, pandas and tqdm at .venv's versions).
AARCH64 = REPO / ".aarch64-python"
GOLDEN_RUN = """
import hashlib, json, platform, sys
import numpy as np
import niasa, niasa._core
from golden_cases import CASES
from niasa.variation import DahlDistribution, FrictionDistribution, FrictionSequence

given = json.loads(open(sys.argv[1]).read()) if len(sys.argv) > 1 else None
drawn = niasa.campaign
current = {}


def campaign(*args, **kwargs):
    if "friction" in current:
        kwargs["friction"] = current["friction"]
    result = drawn(*args, **kwargs)
    current["steps"] = result.steps
    return result


niasa.campaign = campaign  # golden_cases looks it up at each call
digests, draws = {}, {}
for name, case in CASES.items():
    current.clear()
    digests[name] = case()
    if "steps" in current:
        steps = current["steps"]
        one = steps[steps["controller"] == steps["controller"].iloc[0]]
        draws[name] = {"sigma": one["sigma"].tolist(), "fc": one["fc"].tolist()}
replayed = {}
for name, friction in (draws if given is None else given).items():
    current.clear()
    current["friction"] = FrictionSequence(sigma=tuple(friction["sigma"]), fc=tuple(friction["fc"]))
    replayed[name] = CASES[name]()
x = np.linspace(-38.0, 9.0, 100_001)
p = np.concatenate([np.logspace(-300, -1e-9, 50_000), np.linspace(0.0, 1.0, 50_001)])
rng, steps = np.random.default_rng(0), np.zeros(50_000)
transform = {
    "normal_cdf": niasa._core.normal_cdf(x),
    "normal_ppf": niasa._core.normal_ppf(p),
    "relative scales": np.concatenate(FrictionDistribution().scales(rng, steps)),
    "Table 2 draws": np.concatenate(DahlDistribution().draw(rng, steps)),
}
print(json.dumps({
    "machine": platform.machine(),
    "transform": {k: hashlib.sha256(v.tobytes()).hexdigest() for k, v in transform.items()},
    "niasa": niasa.__file__,
    "core": niasa._core.__file__,
    "digests": digests,
    "draws": draws,
    "replayed": replayed,
}))
"""
"""Run by each interpreter: every golden case of tests/golden_cases.py, as tests/test_golden.py
runs them; the per-step friction each campaign case drew; and the campaign cases again with the
friction given (a FrictionSequence) instead of drawn: the draws of the file named on the command
line (the host's), else its own; and the digests of the draw transform on many points (the normal
CDF over [-38, 9], its quantile over (0, 1) and 50,000 draws of each default distribution)."""


PIP_OFFLINE = ("--quiet", "--no-index", "--no-deps", "--no-compile", "--disable-pip-version-check")
"""pip install's options for the one local wheel."""


def _aarch64_python() -> list[str]:
    """The command that runs the emulated interpreter (scripts/aarch64_python.sh's); skips,
    saying why, where emulation cannot be had."""
    if shutil.which("qemu-aarch64") is None:
        pytest.skip("no qemu-aarch64 (Debian: qemu-user, installed by scripts/setup.sh test)")
    # At once when it is ready for .venv's package versions (its stamp), else prepared now.
    done = subprocess.run(
        ["bash", str(REPO / "scripts" / "aarch64_python.sh")],
        capture_output=True,
        text=True,
        timeout=1800,
        check=False,
    )
    if done.returncode != 0:
        pytest.skip(f"scripts/aarch64_python.sh could not prepare it: {done.stderr[-1000:]}")
    sysroot = AARCH64 / "sysroot"
    return ["qemu-aarch64", "-L", str(sysroot), str(sysroot / "usr/bin/python3.11"), "-S"]


def _golden_run(python: list[str], path: list[Path], cwd: Path, *args: str) -> dict:
    env = {"PATH": os.environ.get("PATH", "/usr/bin:/bin"), "HOME": str(cwd)}
    env["PYTHONPATH"] = os.pathsep.join(str(p) for p in path)
    run = subprocess.run(
        [*python, "-c", GOLDEN_RUN, *args],
        env=env,
        cwd=cwd,
        capture_output=True,
        text=True,
        timeout=1800,
        check=False,
    )
    assert run.returncode == 0, run.stderr[-3000:]
    return json.loads(run.stdout)


@pytest.fixture(scope="module")
def golden_runs(tmp_path_factory) -> tuple[dict, dict]:
    """GOLDEN_RUN on this host (the package under test) and on the emulated aarch64 CPU (the
    aarch64 wheel, installed by the emulated interpreter's own pip, which checks its tags
    against that platform), the second given the host's friction draws to replay."""
    python = _aarch64_python()
    (wheel,) = artefacts("manylinux_aarch64")
    (pip_wheel,) = (AARCH64 / "pip").glob("pip-*.whl")
    tmp = tmp_path_factory.mktemp("aarch64")
    site = tmp / "site"
    install = subprocess.run(
        [*python, f"{pip_wheel}/pip", "install", *PIP_OFFLINE, "--target", str(site), str(wheel)],
        env={"PATH": os.environ.get("PATH", "/usr/bin:/bin"), "HOME": str(tmp)},
        cwd=tmp,
        capture_output=True,
        text=True,
        timeout=900,
        check=False,
    )
    assert install.returncode == 0, install.stdout[-3000:] + install.stderr[-3000:]

    host = _golden_run([sys.executable], [REPO / "tests"], tmp)
    draws = tmp / "draws.json"
    draws.write_text(json.dumps(host["draws"]))
    arm = _golden_run(python, [site, AARCH64 / "site", REPO / "tests"], tmp, str(draws))
    assert arm["machine"] == "aarch64"
    assert Path(arm["niasa"]).resolve().is_relative_to(site.resolve())
    assert Path(arm["core"]).name == "_core.abi3.so"
    assert set(arm["digests"]) == set(stored()) == set(host["digests"])
    return host, arm


def _differ(digests: dict[str, str], names: set[str]) -> list[str]:
    golden = stored()
    return sorted(name for name in names if digests[name] != golden[name])


def test_aarch64_wheel_simulates_every_golden_case_bit_for_bit(golden_runs):
    """Fails if the aarch64 wheel computes any golden trace differently from x86-64
    (tests/golden.json, recorded on x86-64 and checked there by tests/test_golden.py): a
    transcendental from a CPU-dependent library, a fused multiply-add formed on one CPU only.
    Every case but the campaigns (whose per-step friction is drawn from numpy's uniforms: the
    tests below)."""
    host, arm = golden_runs
    traces = set(arm["digests"]) - set(host["draws"])
    assert len(traces) >= 20, sorted(traces)
    assert not _differ(host["digests"], traces), "the host build is not the golden one"
    differ = _differ(arm["digests"], traces)
    assert not differ, f"{len(differ)} of {len(traces)} golden traces differ on aarch64: {differ}"


def test_aarch64_wheel_runs_the_golden_campaigns_bit_for_bit_given_the_friction(golden_runs):
    """Fails if a golden campaign's table differs on aarch64 when both CPUs are given the same
    per-step friction (the host's draws, as a FrictionSequence): the campaign machinery, the
    metrics and the table built from them must not depend on the CPU. Also fails if replaying
    the draws does not reproduce the golden table on the host (then the check proves nothing)."""
    host, arm = golden_runs
    campaigns = set(host["draws"])
    assert len(campaigns) >= 3, sorted(campaigns)
    assert not _differ(host["replayed"], campaigns), "replayed draws are not the golden table"
    differ = _differ(arm["replayed"], campaigns)
    assert not differ, f"{len(differ)} of {len(campaigns)} campaigns differ on aarch64: {differ}"


def test_aarch64_wheel_draws_the_golden_campaigns_friction_bit_for_bit(golden_runs):
    """Fails if the per-step friction a golden campaign draws from its seed differs on aarch64,
    and with it the campaign's digest, or if the draw transform differs on any of 300,000
    points (Φ, Φ⁻¹, 200,000 draws of the default and Table 2 distributions): a draw transform
    that depends on the CPU (scipy's least-squares moment fit and ``ndtr``/``ndtri`` did, by
    1-2 ulp of fc, until niasa.variation.TruncatedNormal moved into niasa-core's
    truncated_normal.rs)."""
    host, arm = golden_runs
    differ = sorted(k for k in host["transform"] if arm["transform"][k] != host["transform"][k])
    assert not differ, f"the draw transform differs on aarch64: {differ}"
    assert arm["draws"] == host["draws"]
    differ = _differ(arm["digests"], set(host["draws"]))
    assert not differ, f"{len(differ)} golden campaigns differ on aarch64: {differ}"
