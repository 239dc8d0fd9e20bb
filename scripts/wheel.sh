#!/usr/bin/env bash
# Release artefacts into dist/, each wheel for every CPython >= 3.10 (abi3), extension stripped:
#   manylinux_x86_64   Linux x86-64, glibc >= 2.17 (cp310-abi3-manylinux_2_17_x86_64, alias
#                      manylinux2014)
#   manylinux_aarch64  Linux aarch64, glibc >= 2.17 (cp310-abi3-manylinux_2_17_aarch64, alias
#                      manylinux2014), cross-built for aarch64-unknown-linux-gnu
#   musllinux_x86_64   Linux x86-64, musl >= 1.2 (cp310-abi3-musllinux_1_2_x86_64), cross-built
#                      for x86_64-unknown-linux-musl
#   sdist              the source distribution
# The wheels are linked by zig (ziglang from PyPI) against the oldest C library their tag allows
# (glibc 2.17's symbol versions; musl 1.2), so no manylinux or musllinux container is needed.
# The build tools go into their own venv, .venv-build; the Rust targets of the cross builds are
# added with rustup when missing.
# Needs the Rust toolchain and CPython >= 3.10, like scripts/setup.sh.
# Usage: bash scripts/wheel.sh [ARTEFACT...]   (default: all four, in the order above; only the
# named ones are rebuilt, the others in dist/ are kept)
set -euo pipefail
cd "$(dirname "$0")/.."
all=(manylinux_x86_64 manylinux_aarch64 musllinux_x86_64 sdist)
artefacts=("$@")
[ "${#artefacts[@]}" -gt 0 ] || artefacts=("${all[@]}")
for artefact in "${artefacts[@]}"; do
  if [[ " ${all[*]} " != *" $artefact "* ]]; then
    echo "wheel.sh: unknown artefact '$artefact' (one of: ${all[*]})" >&2
    exit 2
  fi
done

venv=.venv-build
if [ ! -x "$venv/bin/python" ]; then
  python3 -m venv "$venv"
fi
"$venv/bin/python" -m pip install --quiet --disable-pip-version-check \
  "maturin>=1.9.4,<2" "ziglang>=0.13,<0.18" "auditwheel>=6"
export PATH="$PWD/$venv/bin:$PATH"
mkdir -p dist

# One wheel: its maturin options, the file names it replaces, and the platform tag auditwheel must
# find possible (the newest C library the extension's symbols allow, here the oldest of its tag).
wheel() {
  local target="$1" compatibility="$2" files="$3" platform="$4"
  local options=(--release --strip --zig --compatibility "$compatibility" --out dist)
  if [ -n "$target" ]; then
    if command -v rustup > /dev/null 2>&1 \
      && ! rustup target list --installed | grep -qx "$target"; then
      rustup target add "$target"
    fi
    options+=(--target "$target")
  fi
  # shellcheck disable=SC2086 # $files is a glob
  rm -f dist/niasa-*-$files.whl
  maturin build "${options[@]}"
  # Check what was built: auditwheel reads the C library symbol versions the extension needs
  # and names the oldest platform they allow, which must be the tag's.
  local whl report
  for whl in dist/niasa-*-$files.whl; do
    if [[ "$platform" == musllinux* ]]; then
      musl_check "$whl" || { rm -f "$whl"; exit 1; }
      continue
    fi
    report="$(auditwheel show "$whl")"
    echo "$report"
    if ! grep -Ezq "(consistent with the following|constrains the) platform tag( to)?:?[[:space:]]+\"$platform\"" <<< "$report"; then
      echo "wheel.sh: $whl needs a newer C library than its tag allows ($platform): removed" >&2
      rm -f "$whl"
      exit 1
    fi
  done
}

# The musllinux wheel, checked without auditwheel: on a glibc machine auditwheel 6 takes glibc's
# libc.so (a linker script) for the extension's libc and fails, or, told no library paths,
# reports libc.so as an external library. The extension may need only musl's C library (libc.so
# or libc.musl-x86_64.so.1: musl's dynamic loader serves those names itself) and no glibc
# symbol version.
musl_check() {
  python - "$1" <<'PY'
import io
import sys
import zipfile

from elftools.elf.dynamic import DynamicSection
from elftools.elf.elffile import ELFFile
from elftools.elf.gnuversions import GNUVerNeedSection

ok = True
with zipfile.ZipFile(sys.argv[1]) as whl:
    for name in (n for n in whl.namelist() if n.endswith(".so")):
        elf = ELFFile(io.BytesIO(whl.read(name)))
        needed = [tag.needed for s in elf.iter_sections() if isinstance(s, DynamicSection)
                  for tag in s.iter_tags() if tag.entry.d_tag == "DT_NEEDED"]
        versions = [aux.name for s in elf.iter_sections() if isinstance(s, GNUVerNeedSection)
                    for _, auxiliaries in s.iter_versions() for aux in auxiliaries]
        print(f"{sys.argv[1]}: {name} needs {needed}, symbol versions {versions or 'none'}")
        if set(needed) - {"libc.so", "libc.musl-x86_64.so.1"} or versions:
            print(f"wheel.sh: {name} needs more than musl's C library: removed", file=sys.stderr)
            ok = False
sys.exit(0 if ok else 1)
PY
}

for artefact in "${artefacts[@]}"; do
  case "$artefact" in
    manylinux_x86_64)
      wheel "" manylinux2014 "*manylinux*_x86_64" "manylinux_2_(5|12|17)_x86_64"
      ;;
    manylinux_aarch64)
      wheel aarch64-unknown-linux-gnu manylinux2014 "*manylinux*_aarch64" "manylinux_2_17_aarch64"
      ;;
    musllinux_x86_64)
      wheel x86_64-unknown-linux-musl musllinux_1_2 "*musllinux*_x86_64" "musllinux_1_(1|2)_x86_64"
      ;;
    sdist)
      rm -f dist/niasa-*.tar.gz
      maturin sdist --out dist
      ;;
  esac
done

# What is in dist/: every artefact's size, and each wheel's tags.
python - <<'PY'
import pathlib
import zipfile

for path in sorted(pathlib.Path("dist").glob("niasa-*")):
    line = f"{path.name}  {path.stat().st_size / 1024:.0f} KiB"
    if path.suffix == ".whl":
        with zipfile.ZipFile(path) as whl:
            wheel = next(n for n in whl.namelist() if n.endswith(".dist-info/WHEEL"))
            tags = [t.split(": ", 1)[1] for t in whl.read(wheel).decode().splitlines()
                    if t.startswith("Tag: ")]
        line += "  tags: " + ", ".join(tags)
    print(line)
PY
