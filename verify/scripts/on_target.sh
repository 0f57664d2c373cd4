#!/usr/bin/env bash
# Every generated controller on an emulated Cortex-M4F, compared bit for bit with the host.
#
#   verify/scripts/on_target.sh [SPEC...]        (default: every shipped spec, as .ci/run)
#
# 1. `verify record-inputs` runs every generated controller of the specs in closed loop on
#    every scenario (STEPS controller steps each, default 200) and records what each saw
#    (x, u_prev, the preview when its Input takes one) and answered (u bits, status,
#    iterations) — regenerated from the current code on every run, nothing checked in.
# 2. verify/target-run (outside the workspace) embeds that recording and replays it, one
#    fresh Controller::new() per record; it is built for thumbv7em-none-eabihf (release,
#    fat LTO) and for the host, from the same source.
# 3. QEMU runs the firmware: -M mps2-an386 -cpu cortex-m4, semihosting output and exit,
#    -icount shift=0 so that SysTick counts guest instructions (one tick = 40 instructions,
#    checked by the firmware's calibration at start-up).
# 4. Fails when the firmware or the host replay reports a step whose output differs from the
#    recording, when the two programs' outputs differ in any line, or when QEMU fails.
#    On success it prints the instructions per step, median and max, per controller and
#    scenario (verify/TARGET.md).
#
# Needs: rustup target thumbv7em-none-eabihf, qemu-system-arm (apt-get install -y
# qemu-system-arm). Keeps its outputs in $OUT (default: a temporary directory).
set -euo pipefail
root="$(cd "$(dirname "$0")/../.." && pwd)"
cd "$root"
# shellcheck source=cargo_paths.sh
source verify/scripts/cargo_paths.sh
target=thumbv7em-none-eabihf
host="$(rustc -vV | sed -n 's/^host: //p')"
firmware_dir=verify/target-run
steps="${STEPS:-200}"

specs=("$@")
if [ "${#specs[@]}" -eq 0 ]; then
  for spec in spec/*.toml spec/examples/*.toml; do
    [ "$(basename "$spec")" = Cargo.toml ] || specs+=("$spec")
  done
fi
command -v qemu-system-arm >/dev/null ||
  { echo "on_target.sh: qemu-system-arm not found (apt-get install -y qemu-system-arm)" >&2; exit 1; }

if [ -n "${OUT:-}" ]; then
  mkdir -p "$OUT"
  # absolute: the replay's build script reads the recording from its own directory
  work="$(cd "$OUT" && pwd)"
else
  work="$(mktemp -d)"
  trap 'rm -rf "$work"' EXIT
fi

echo "recording closed-loop inputs (${steps} steps per controller and scenario)"
verify_bin="$(cargo_executable verify -q --profile test -p verify)"
"$verify_bin" record-inputs "${specs[@]}" --steps "$steps" --out "$work/inputs.bin"

export TARGET_RUN_INPUTS="$work/inputs.bin"
manifest="$firmware_dir/Cargo.toml"
echo "building the replay for $target and for $host"
# (outside the workspace: in its own target directory, or CARGO_TARGET_DIR's)
firmware="$(cargo_executable target-run -q --release --manifest-path "$manifest" --target "$target")"
host_replay="$(cargo_executable target-run -q --release --manifest-path "$manifest" --target "$host")"

echo "running on qemu-system-arm (mps2-an386, cortex-m4, -icount shift=0)"
target_status=0
host_status=0
timeout 600 qemu-system-arm -M mps2-an386 -cpu cortex-m4 -nographic -icount shift=0 \
  -semihosting-config enable=on,target=native \
  -kernel "$firmware" > "$work/target.txt" ||
  target_status=$?
"$host_replay" > "$work/host.txt" || host_status=$?

grep '^calibration' "$work/target.txt" || true
failed=0
for side in target host; do
  status_var="${side}_status"
  if [ "${!status_var}" -ne 0 ]; then
    echo "on_target.sh: the $side replay failed (exit status ${!status_var}):" >&2
    grep -E '^(result .* error|error|calibration FAILED)|MISMATCH' "$work/$side.txt" | head -20 >&2 || true
    failed=1
  fi
done
# The lines both programs print, without the target's tick column.
comparable() { grep -E '^(record|step|result|done) ' "$1" | sed -E 's/^(step .*) [^ ]+$/\1/'; }
if ! diff <(comparable "$work/host.txt") <(comparable "$work/target.txt") > "$work/diff.txt"; then
  echo "on_target.sh: target and host outputs differ (< host, > target):" >&2
  head -20 "$work/diff.txt" >&2
  failed=1
fi
grep '^done' "$work/target.txt" || echo "on_target.sh: the firmware did not finish" >&2
[ "$failed" -eq 0 ] || exit 1

echo
echo "target outputs = host outputs = the host's closed loop, bit for bit, on every step"
echo
echo "| controller | scenario | steps | instructions per step, median | max |"
echo "| --- | --- | ---: | ---: | ---: |"
awk '
  function commas(n,  s, out) {
    s = sprintf("%d", n); out = ""
    while (length(s) > 3) { out = "," substr(s, length(s) - 2) out; s = substr(s, 1, length(s) - 3) }
    return s out
  }
  $1 == "timing" { printf "| %s | %s | %d | %s | %s |\n", $2, $3, $4, commas($5), commas($6) }' "$work/target.txt"
