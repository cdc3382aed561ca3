#!/usr/bin/env bash
# libm vs micromath on the Cortex-M4F (docs/micromath.md): build tools/mathbench for
# thumbv7em-none-eabihf (the toolchain choice of tools/fsw-embedded.sh), then run it under
# QEMU mps2-an386 once per bench with the instruction-count plugin
# (tools/qemu-insn-per-tick.c) on that bench's marks mb_<k>_begin / mb_<k>_end, and print
# instructions per call (min / median / p99 / max) less the identity bench's median.
# Then the accuracy table on the host (cargo run --release).
#
#   bash tools/mathbench/run.sh        (needs qemu-system-arm, gcc, llvm-nm-22)
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/../.."
# shellcheck source=tools/fsw-embedded.sh
source tools/fsw-embedded.sh
unset CARGO_PROFILE_RELEASE_LTO

TARGET=thumbv7em-none-eabihf
TARGET_DIR=target/mathbench
ELF=$TARGET_DIR/$TARGET/release/mathbench
PLUGIN=$TARGET_DIR/insn-per-tick.so
NM=${NM:-llvm-nm-22}

select_toolchain "$TARGET"
run env "${CMD_ENV[@]}" "$CARGO_BIN" build --release --manifest-path tools/mathbench/Cargo.toml \
    "${STD_FLAGS[@]}" --target "$TARGET" --target-dir "$TARGET_DIR"
gcc -O2 -shared -fPIC -o "$PLUGIN" tools/qemu-insn-per-tick.c

names=$(grep -o '^ *"[^"]*", *-\?[0-9A-Z.e]*,' tools/mathbench/src/main.rs | sed 's/^ *"\([^"]*\)".*/\1/')
mapfile -t NAMES <<<"$names"
addr() { echo "0x$("$NM" "$ELF" | awk -v s="$1" '$3 == s {print $1}')"; }
printf '%-20s %7s %7s %7s %7s   (instructions per call, identity bench subtracted)\n' bench min median p99 max
base=
for k in "${!NAMES[@]}"; do
    out=$TARGET_DIR/insn_$k.txt
    qemu-system-arm -machine mps2-an386 -cpu cortex-m4 -display none -monitor none -serial none \
        -semihosting-config enable=on,target=native -kernel "$ELF" \
        -plugin "$PLUGIN,begin=$(addr "mb_${k}_begin"),end=$(addr "mb_${k}_end"),out=$out" >/dev/null
    read -r mn md p99 mx < <(awk '/per fsw step/ {print $9, $11, $13, $15}' "$out")
    [ -n "$base" ] || base=$md
    printf '%-20s %7d %7d %7d %7d\n' "${NAMES[$k]}" $((mn - base)) $((md - base)) $((p99 - base)) $((mx - base))
done
echo "(identity bench: $base instructions per call of marks and data movement, subtracted above)"
echo
cargo run --release --quiet --manifest-path tools/mathbench/Cargo.toml --target-dir "$TARGET_DIR"
