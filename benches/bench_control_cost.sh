#!/usr/bin/env bash
# Instructions per `update` of niasa-control's C ABI (release static library, this machine's
# CPU), counted by valgrind's callgrind: the inclusive instruction count of each exported
# update function (its callees, e.g. NIASA's exp, included) over N calls, divided by N.
# Target (issue 26): at most 150 for f32 NIASA on x86-64.
# Usage: benches/bench_control_cost.sh [N]   (default 100000 calls per law)
set -euo pipefail
cd "$(dirname "$0")/.."
n="${1:-100000}"
command -v valgrind > /dev/null || { echo "valgrind is not installed (scripts/setup.sh test)" >&2; exit 1; }
cargo build --release --quiet -p niasa-control-ffi
target=$(cargo metadata --format-version 1 --no-deps | python3 -c 'import json, sys; print(json.load(sys.stdin)["target_directory"])')
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
cc -std=gnu11 -O2 -Icrates/niasa-control-ffi/include benches/control_cost.c \
  "$target/release/libniasa_control_ffi.a" -lgcc_s -lutil -lrt -lpthread -lm -ldl -lc -o "$dir/cost"
valgrind --tool=callgrind --callgrind-out-file="$dir/cg.out" "$dir/cost" "$n" > /dev/null 2>&1
callgrind_annotate --inclusive=yes --threshold=100 "$dir/cg.out" > "$dir/annotated.txt"
echo "instructions per update ($(uname -m), $n calls each, callgrind, inclusive):"
for fn in niasa_pid_f64_update niasa_pid_f32_update_counts niasa_niasa_f64_update \
  niasa_niasa_f32_update_counts; do
  ir=$(grep -E "[: ]${fn}( |$)" "$dir/annotated.txt" | head -1 | awk '{gsub(",", "", $1); print $1}')
  printf '  %-32s %6.1f\n' "$fn" "$(python3 -c "print(${ir:-0} / $n)")"
done

# The Cortex-M4F: instructions (not cycles) per update counted by QEMU (mps2-an386,
# `-icount shift=0`: one virtual nanosecond per instruction, read with SysTick), in the
# firmware of tests/qemu built with its `cost` feature (laws built without std: libm).
if command -v qemu-system-arm > /dev/null && rustup target list --installed 2> /dev/null | grep -qx thumbv7em-none-eabihf; then
  (cd tests/qemu && cargo build --quiet --release --features cost --target thumbv7em-none-eabihf \
    --target-dir "$target/qemu-cost")
  echo "instructions per update (Cortex-M4F under QEMU -icount, $((2000 / 64 * 64)) calls each):"
  qemu-system-arm -machine mps2-an386 -cpu cortex-m4 -nographic -monitor none \
    -semihosting-config enable=on,target=native -icount shift=0 \
    -kernel "$target/qemu-cost/thumbv7em-none-eabihf/release/niasa-control-qemu" | sed 's/^/  /'
else
  echo "(no qemu-system-arm or thumbv7em-none-eabihf target: the Cortex-M4F count is skipped)"
fi
