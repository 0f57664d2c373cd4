#!/usr/bin/env bash
# Code size of each generated controller on a Cortex-M4F (thumbv7em-none-eabihf), release.
#
# For every controller, size-probe/ (a tiny no_std staticlib outside the workspace, fat LTO,
# opt-level 3, panic = abort) is built with that controller's feature alone: one
# `extern "C" fn probe_<controller>` that calls `step`. The staticlib is then linked with
# --gc-sections from that entry point, so the image holds exactly what one `step` needs.
# Its symbols are split into the controller's own (generated code, its constant tables) and
# the runtime it pulls in (compiler_builtins: double-precision soft-float — the M4F's FPU is
# single precision — and memcpy/memclr), and the table is printed as Markdown. The last column
# counts the call sites of core::panicking::* left in the image (bounds checks the optimizer could
# not remove: the generated code never takes them, but the panic path is linked).
#
# With --check-no-panics (used by .ci/run) the script exits 1, after the table, when any
# controller's image still holds a panic call site: the generated `step` must be panic-free.
# Controller names (e.g. full_car_f32_tsfo_mpc) restrict the table to them.
#
# Needs the target (rustup target add thumbv7em-none-eabihf) and GNU binutils for ARM
# (apt-get install -y binutils-arm-none-eabi).
set -euo pipefail
check_no_panics=0
only=()
for arg in "$@"; do
  case "$arg" in
    --check-no-panics) check_no_panics=1 ;;
    -*) echo "usage: code_size.sh [--check-no-panics] [CONTROLLER...]" >&2; exit 2 ;;
    *) only+=("$arg") ;;
  esac
done
here="$(cd "$(dirname "$0")" && pwd)"
# shellcheck source=cargo_paths.sh
source "$here/cargo_paths.sh"
probe="$here/size-probe"
target=thumbv7em-none-eabihf
# size-probe is outside the workspace: its own target directory (or CARGO_TARGET_DIR's)
probe_target="$(cargo_target_dir "$probe/Cargo.toml")"
# Every controller of every shipped module (f64 and f32).
controllers=(vehicle_lqr vehicle_mpc vehicle_tsfo_mpc vehicle_zoh_lqr vehicle_zoh_mpc vehicle_zoh_tsfo_mpc vehicle_f32_lqr vehicle_f32_mpc vehicle_f32_tsfo_mpc vehicle_zoh_f32_lqr vehicle_zoh_f32_mpc vehicle_zoh_f32_tsfo_mpc mass_spring_lqr mass_spring_mpc dc_motor_servo_lqr dc_motor_servo_mpc half_car_lqr half_car_mpc half_car_tsfo_mpc full_car_lqr full_car_mpc full_car_tsfo_mpc full_car_f32_lqr full_car_f32_mpc full_car_f32_tsfo_mpc)
if [ "${#only[@]}" -gt 0 ]; then
  for c in "${only[@]}"; do
    [[ " ${controllers[*]} " == *" $c "* ]] ||
      { echo "code_size.sh: no controller $c (one of: ${controllers[*]})" >&2; exit 2; }
  done
  controllers=("${only[@]}")
fi

for tool in arm-none-eabi-ld arm-none-eabi-size arm-none-eabi-nm arm-none-eabi-objdump; do
  command -v "$tool" >/dev/null || { echo "code_size.sh: $tool not found (apt-get install -y binutils-arm-none-eabi)" >&2; exit 1; }
done
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT

with_panics=()
echo "| controller | .text, controller | .rodata, controller | .text, runtime (soft-float f64, mem*) | linked .text | linked .rodata | largest functions (bytes) | panic call sites |"
echo "| --- | --- | --- | --- | --- | --- | --- | --- |"
for c in "${controllers[@]}"; do
  cargo build -q --release --target "$target" --features "$c" --manifest-path "$probe/Cargo.toml"
  elf="$work/$c.elf"
  arm-none-eabi-ld --gc-sections -e "probe_$c" -u "probe_$c" -o "$elf" \
    "$probe_target/$target/release/libsize_probe.a"
  read -r text rodata < <(arm-none-eabi-size -A -d "$elf" |
    awk '$1 == ".text" { t = $2 } $1 == ".rodata" { r = $2 } END { print t + 0, r + 0 }')
  # nm: address size type name (sizes in decimal); runtime = compiler_builtins and __aeabi_* / __*.
  arm-none-eabi-nm -S -C -t d --size-sort "$elf" > "$work/$c.nm"
  read -r own_text own_rodata rt_text < <(awk '
    NF >= 4 {
      name = $4; for (i = 5; i <= NF; i++) name = name " " $i
      runtime = (name ~ /^compiler_builtins::/ || name ~ /^__/)
      text = ($3 ~ /^[tTwW]$/); ro = ($3 ~ /^[rR]$/)
      if (runtime && text) rt += $2
      else if (text) ot += $2
      else if (ro) orr += $2
    }
    END { print ot + 0, orr + 0, rt + 0 }' "$work/$c.nm")
  largest=$(awk 'NF >= 4 && $3 ~ /^[tT]$/ && $4 !~ /^(compiler_builtins::|__)/ {
      name = $4; for (i = 5; i <= NF; i++) name = name " " $i
      sub(/^generated::/, "", name); print ($2 + 0) "\t" name }' "$work/$c.nm" |
    sort -rn | head -3 | awk -F'\t' '{ printf "%s`%s` %d", (NR > 1 ? ", " : ""), $2, $1 }')
  panics=$(arm-none-eabi-objdump -d -C "$elf" | awk '
    /^[0-9a-f]+ <.*>:$/ { inside = ($0 ~ /<core::panicking::/) }
    /^ +[0-9a-f]+:/ && /<core::panicking::/ && !inside { n++ }
    END { print n + 0 }')
  echo "| $c | $own_text | $own_rodata | $rt_text | $text | $rodata | $largest | $panics |"
  [ "$panics" -eq 0 ] || with_panics+=("$c ($panics)")
done

if [ "$check_no_panics" -eq 1 ] && [ "${#with_panics[@]}" -gt 0 ]; then
  echo "code_size.sh: core::panicking call sites left in: ${with_panics[*]}" >&2
  exit 1
fi
