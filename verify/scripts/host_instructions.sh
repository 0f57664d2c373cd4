#!/usr/bin/env bash
# Instructions per generated MPC step on the host, counted by callgrind: a figure that, unlike
# the wall-clock benchmarks, does not move with the machine's load (compare it across commits
# on one toolchain).
#
#   verify/scripts/host_instructions.sh [STEPS]       (default 20000 steps per case)
#
# Replays each recorded closed-loop run of the benchmark suite (`examples/profile_step.rs`)
# under `valgrind --tool=callgrind`, counting only inside the replay loop, and prints one
# Markdown row per case. Needs valgrind (apt-get install -y valgrind).
set -euo pipefail
root="$(cd "$(dirname "$0")/../.." && pwd)"
cd "$root"
# shellcheck source=cargo_paths.sh
source verify/scripts/cargo_paths.sh
steps="${1:-20000}"
command -v valgrind >/dev/null ||
  { echo "host_instructions.sh: valgrind not found (apt-get install -y valgrind)" >&2; exit 1; }
bin="$(cargo_executable profile_step -q --release -p verify-bench --example profile_step)"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
echo "| case | instructions per step |"
echo "| --- | ---: |"
for case in vehicle/bump/mpc vehicle/random/mpc vehicle/bump/tsfo_mpc vehicle/random/tsfo_mpc \
  vehicle_zoh/two_bumps/mpc vehicle_zoh/bump/mpc vehicle_zoh/random/mpc \
  vehicle_zoh/two_bumps/tsfo_mpc vehicle_zoh/bump/tsfo_mpc vehicle_zoh/random/tsfo_mpc; do
  valgrind --tool=callgrind --callgrind-out-file="$work/out" --collect-atstart=no \
    --toggle-collect='*StepTarget*run*' "$bin" "$case" "$steps" >/dev/null 2>"$work/log"
  total=$(sed -n 's/.*I *refs: *\([0-9,]*\).*/\1/p' "$work/log" | tr -d ,)
  [ -n "$total" ] || { cat "$work/log" >&2; exit 1; }
  echo "| $case | $((total / steps)) |"
done
