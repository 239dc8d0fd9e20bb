#!/usr/bin/env bash
# Release artefacts into dist/: one wheel for every CPython >= 3.10 on Linux x86-64 with
# glibc >= 2.17 (tag cp310-abi3-manylinux_2_17_x86_64, alias manylinux2014), extension stripped,
# and the sdist.
# The wheel is linked by zig (ziglang from PyPI) against glibc 2.17's symbol versions, so no
# manylinux container is needed. The build tools go into their own venv, .venv-build.
# Needs the Rust toolchain and CPython >= 3.10, like scripts/setup.sh. Usage: bash scripts/wheel.sh
set -euo pipefail
cd "$(dirname "$0")/.."
venv=.venv-build
if [ ! -x "$venv/bin/python" ]; then
  python3 -m venv "$venv"
fi
"$venv/bin/python" -m pip install --quiet --disable-pip-version-check \
  "maturin>=1.9.4,<2" "ziglang>=0.13,<0.18" "auditwheel>=6"
export PATH="$PWD/$venv/bin:$PATH"

mkdir -p dist
rm -f dist/niasa-*.whl dist/niasa-*.tar.gz
maturin build --release --strip --zig --compatibility manylinux2014 --out dist
maturin sdist --out dist

# Check what was built: auditwheel reads the glibc symbol versions the extension needs and names
# the oldest platform they allow, which must be glibc 2.17 or older; then the tags and sizes.
for whl in dist/niasa-*.whl; do
  report="$(auditwheel show "$whl")"
  echo "$report"
  if ! grep -Eq 'platform tag to "manylinux_2_(5|12|17)_x86_64"' <<< "$report"; then
    echo "wheel.sh: $whl needs a glibc newer than 2.17" >&2
    exit 1
  fi
done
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
