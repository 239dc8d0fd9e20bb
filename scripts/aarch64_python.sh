#!/usr/bin/env bash
# An aarch64 CPython with numpy, scipy, pandas and tqdm, to run under qemu-user (qemu-aarch64):
# what tests/test_wheel_cross.py installs the aarch64 wheel into. Everything goes into
# .aarch64-python/ (git ignores it) and is reused while its stamp matches:
#   sysroot/  Debian bookworm's arm64 CPython 3.11 and the shared libraries it and the wheels
#             load, unpacked with dpkg-deb -x (downloaded by apt-get with a private state
#             directory and APT::Architecture=arm64: the machine's apt and dpkg set-up is left as
#             it is, no foreign architecture is added);
#   site/     the manylinux aarch64 wheels of numpy, scipy, pandas and tqdm from PyPI (pip
#             --platform, binary wheels only), at the versions installed in .venv, so that the
#             two CPUs run the same libraries;
#   pip/      pip's own wheel, which the aarch64 interpreter runs to install the niasa wheel;
#   ready     the stamp: the package versions, written once the interpreter imported them all.
# Run it as `qemu-aarch64 -L .aarch64-python/sysroot .aarch64-python/sysroot/usr/bin/python3.11 -S`
# with PYTHONPATH=.aarch64-python/site. Called by `scripts/setup.sh test`; needs apt-get,
# dpkg-deb, qemu-aarch64 and .venv (or python3) with pip. Usage: bash scripts/aarch64_python.sh
set -euo pipefail
cd "$(dirname "$0")/.."
root="$PWD/.aarch64-python"
python=.venv/bin/python
[ -x "$python" ] || python=python3
packages=(numpy scipy pandas tqdm)
pins="$("$python" - "${packages[@]}" <<'PY'
import importlib.metadata as metadata
import sys

pins = []
for name in sys.argv[1:]:
    try:
        pins.append(f"{name}=={metadata.version(name)}")
    except metadata.PackageNotFoundError:
        pins.append(name)
print(" ".join(pins))
PY
)"
# The stamp names what was asked for: the pins and this script's package list below.
debs=(libc6 libgcc-s1 libstdc++6 gcc-12-base zlib1g libexpat1 libbz2-1.0 liblzma5 libffi8
  libuuid1 libssl3 libcrypt1 libsqlite3-0 libzstd1
  python3.11-minimal libpython3.11-minimal libpython3.11-stdlib)
stamp="python3.11 arm64 (${debs[*]}); ${pins}"
if [ -f "$root/ready" ] && [ "$(cat "$root/ready")" = "$stamp" ]; then
  echo "aarch64_python.sh: .aarch64-python is ready ($pins)"
  exit 0
fi
for tool in apt-get dpkg-deb qemu-aarch64; do
  if ! command -v "$tool" > /dev/null 2>&1; then
    echo "aarch64_python.sh: no $tool" >&2
    exit 1
  fi
done

rm -rf "$root"
mkdir -p "$root/apt/lists/partial" "$root/apt/cache/archives/partial" "$root/debs" \
  "$root/sysroot" "$root/site" "$root/pip"
touch "$root/apt/status"
apt=(-o "Dir::State::Lists=$root/apt/lists" -o "Dir::Cache=$root/apt/cache"
  -o "Dir::State::status=$root/apt/status" -o APT::Architecture=arm64
  -o "APT::Architectures::=arm64" -o Acquire::Languages=none
  -o Acquire::IndexTargets::deb::DEP-11::DefaultEnabled=false -o Debug::NoLocking=true)
apt-get "${apt[@]}" update -qq
# apt-get download writes into the current directory, as the _apt user where it can.
chmod 777 "$root/debs"
(cd "$root/debs" && apt-get "${apt[@]}" download -qq "${debs[@]}")
for deb in "$root"/debs/*.deb; do
  dpkg-deb -x "$deb" "$root/sysroot"
done
rm -rf "$root/apt" "$root/debs"

"$python" -m pip install --quiet --disable-pip-version-check --no-compile --target "$root/site" \
  --only-binary=:all: --implementation cp --python-version 3.11 \
  --platform manylinux2014_aarch64 --platform manylinux_2_17_aarch64 \
  --platform manylinux_2_28_aarch64 ${pins}
"$python" -m pip download --quiet --disable-pip-version-check --no-deps --only-binary=:all: \
  --dest "$root/pip" pip

# The check: the emulated interpreter imports every package, from site/, as aarch64 code.
PYTHONPATH="$root/site" qemu-aarch64 -L "$root/sysroot" "$root/sysroot/usr/bin/python3.11" -S - \
  "$root/site" "${packages[@]}" <<'PY'
import importlib
import platform
import sys
from pathlib import Path

assert platform.machine() == "aarch64", platform.machine()
for name in sys.argv[2:]:
    module = importlib.import_module(name)
    assert Path(module.__file__).is_relative_to(sys.argv[1]), module.__file__
    print(f"aarch64_python.sh: {name} {module.__version__} imports on {platform.machine()}")
PY
echo "$stamp" > "$root/ready"
echo "aarch64_python.sh: ready in $root ($(du -sh "$root" | cut -f1))"
