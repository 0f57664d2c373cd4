#!/usr/bin/env bash
# Regenerate BENCHMARKS.md at the workspace root from the benchmarks' own Markdown output.
#
#   verify/scripts/benchmarks.sh            # short settings: a few minutes on 2 cores
#
# Runs, in one go: the solver comparison (verify/bench/benches/solvers.rs: the generated controllers,
# clarabel, and DAQP / OSQP when they can be built, on the same recorded QPs, passes interleaved),
# the iteration counts (verify/bench/benches/iterations.rs), the scaling with the horizon
# (verify/bench/benches/scaling.rs: step time, tables and synthesis time for Np = 10 … 80, synthesis
# also at SYNTH_NP, default 300), the wall time of `synth build` of the cars
# (verify/scripts/synth_time.sh) and, when the ARM tools are installed, the Cortex-M4F code sizes
# (verify/scripts/code_size.sh). The file is written only at the end, from
# what this run printed, with the machine, its load and the commit beside the numbers.
#
# Settings (environment): PASSES (generated code, default 10), SOLVER_PASSES (other solvers,
# default 3), SAMPLES (random inputs of the iteration benchmark, default 20000),
# SKIP_CODE_SIZE=1, NO_DAQP=1, NO_OSQP=1; BENCH_SPECS=full_car,vehicle limits the solver comparison
# to those specs (a partial run: the file then lacks the others' rows). DAQP needs python3 with pip (PyPI reachable), tar and a
# C compiler (DAQP_SDIST_DIR: a download cache); OSQP needs cmake.
set -euo pipefail
root="$(cd "$(dirname "$0")/../.." && pwd)"
cd "$root"
passes="${PASSES:-10}"
solver_passes="${SOLVER_PASSES:-3}"
samples="${SAMPLES:-20000}"
synth_np="${SYNTH_NP:-300}"
features=()
if [[ "${NO_DAQP:-0}" != 1 ]] && command -v python3 >/dev/null && python3 -m pip --version >/dev/null 2>&1 && command -v cc >/dev/null; then
  features+=(daqp)
fi
if [[ "${NO_OSQP:-0}" != 1 ]] && command -v cmake >/dev/null; then
  features+=(osqp)
fi
feature_list="$(IFS=,; echo "${features[*]:-}")"
feature_args=()
[[ -n "$feature_list" ]] && feature_args=(--features "$feature_list")
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT

load_before="$(cut -d' ' -f1-3 /proc/loadavg)"
# All CPU ticks and the ticks the hypervisor stole (Linux /proc/stat; empty elsewhere).
cpu_ticks() { awk '/^cpu /{t = 0; for (i = 2; i <= NF; i++) t += $i; print t, $9}' /proc/stat 2>/dev/null || true; }
ticks_before="$(cpu_ticks)"
solvers_cmd="cargo bench -p verify-bench --bench solvers ${feature_args[*]:-} -- --passes $passes --solver-passes $solver_passes"
iterations_cmd="cargo bench -p verify-bench --bench iterations ${feature_args[*]:-} -- --samples $samples"
echo "benchmarks.sh: $solvers_cmd" >&2
$solvers_cmd >"$tmp/solvers.md"
echo "benchmarks.sh: $iterations_cmd" >&2
$iterations_cmd >"$tmp/iterations.md"
scaling_cmd="cargo bench -p verify-bench --bench scaling -- --passes $passes --synth-np $synth_np"
echo "benchmarks.sh: $scaling_cmd" >&2
$scaling_cmd >"$tmp/scaling.md"
code_size="skipped (SKIP_CODE_SIZE=1, or no thumbv7em-none-eabihf target / binutils-arm-none-eabi)."
if [[ "${SKIP_CODE_SIZE:-0}" != 1 ]] && command -v arm-none-eabi-nm >/dev/null; then
  echo "benchmarks.sh: verify/scripts/code_size.sh" >&2
  verify/scripts/code_size.sh >"$tmp/code_size.md"
  code_size="$(cat "$tmp/code_size.md")"
fi
# synth build of the cars (the issue's target for the full car: at most 1 s)
synth_times=""
for car in spec/half_car.toml spec/full_car.toml spec/full_car_f32.toml; do
  echo "benchmarks.sh: SPEC=$car verify/scripts/synth_time.sh" >&2
  synth_times+="$(SPEC="$car" verify/scripts/synth_time.sh 2>/dev/null)"$'\n\n'
done
load_after="$(cut -d' ' -f1-3 /proc/loadavg)"
ticks_after="$(cpu_ticks)"
steal="not measured (no /proc/stat)"
if [[ -n "$ticks_before" && -n "$ticks_after" ]]; then
  steal="$(echo "$ticks_before $ticks_after" |
    awk '{d = $3 - $1; printf "%.1f %%", (d > 0 ? 100 * ($4 - $2) / d : 0)}')"
fi

cpu="$(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2- | sed 's/^ *//')"
{
  cat <<HEADER
# Benchmarks

Written by \`verify/scripts/benchmarks.sh\` from the benchmarks' output; do not edit by hand —
run the script again. Measured $(date -u '+%Y-%m-%d %H:%M UTC') at commit \`$(git rev-parse --short HEAD)\`$(git diff --quiet HEAD -- . ':!BENCHMARKS.md' || echo ' (with uncommitted changes)'),
on \`$cpu\`, $(nproc) cores, $(rustc --version | cut -d' ' -f1-2); load average $load_before before
and $load_after after the run; CPU time stolen by the hypervisor during the run: $steal. **The
machine may be shared** (load above 0 means other work ran beside the benchmarks; stolen time,
that a virtual machine's host ran other guests on its cores): absolute times are then inflated
and noisy, and the ratios of one interleaved run (the methods timed in alternating passes over
the same QPs) are what to compare.

## What is measured

Every benchmark first runs the closed loop of \`spec/vehicle.toml\` (the paper's settings: Euler,
hard constraints), \`spec/vehicle_zoh.toml\` (ZOH, soft constraints, road preview) and
\`spec/full_car.toml\` (four actuators, the wheelbase preview of four roads: its bump and the
first seed of its random road) on their roads and records every controller input. It then replays each recorded run in order through one
controller instance, so the warm start and the active sets are those of real use. The QPs handed
to the other solvers are the generated module's own \`qp_data\` at each recorded step (T–SFO MPC: at
the weights its \`schedule\` chose). Every other solver's answer is checked against the generated
solver's before anything is timed, and the run aborts at the first disagreement: ‖Δz‖∞ and the
constraint violation within the solver's tolerance, same status (solved or infeasible).

- **DAQP** 0.11 (feature \`daqp\`): the C sources of the \`daqp\` Python package's source
  distribution, fetched by \`verify/build.rs\` with \`pip download\` and compiled with \`cc\` at
  \`-O3 -march=native\` (\`DAQP_NATIVE=0\` drops the latter). Its best formulation: rows of \`A z ≤ b\`
  with one non-zero become simple bounds, a row and its negative one two-sided row. One workspace
  per run, warm-started from the last working set; before each solve \`f\` and the bounds are
  written in place and the LDP updated; when \`H\` changes (T–SFO MPC) DAQP refactors it and forms
  \`M = A R⁻¹\` again. Its time is that whole update + solve. Default tolerances (primal 1e-6).
- **clarabel** 0.11, default settings (tolerances 1e-8), presolve off (required for data updates):
  a new solver per QP, or one solver with its data overwritten (an interior-point method cannot
  warm-start, so reuse saves only the setup).
- **OSQP** 0.6.3 (feature \`osqp\`, the \`osqp\` crate 0.6; needs cmake), warm-started, data updated
  in place, at its default eps 1e-3 and at 1e-6 with polishing.

- **The floor** (\`verify/bench/src/floor.rs\`): the arithmetic a step cannot avoid, as tight loops
  over tables of the module's sizes, without checks, active-set search or warm start — what a
  solver *told* the step's optimal active set would still compute: the bounds along the free
  response; the gradient (and, T–SFO MPC, \`H(q)\` over the move block's lower triangle, its
  factor, and the module's own \`schedule\`); the KKT solution on the known working rows; every
  row's slack at the answer (the paired product) and their minimum — where the module screens
  its slack checks, screened the same way, with the products of the blocks its screen does not
  pass (their number, like the active set, taken from the module's own answer). "step ÷ floor"
  is how far the generated step is above it. Its loops are those of a plant of one input: the
  full car has no floor (–), and no rows of random inputs in the iteration counts.
- The **stage rows** (\`generated … alone\`) time the public pieces one at a time: \`schedule\`,
  \`qp_data\` (the whole \`H\` and a copy of \`A\`, which \`step\` does not form) and \`qp::solve\` (the
  generic entry, which checks and normalizes its rows), so they add up to more than a step.

Iterations: dual active-set (generated, per controller step including a fallback solve; DAQP),
interior-point (clarabel), ADMM (OSQP checks termination every 25).

HEADER
  echo "Command: \`$solvers_cmd\`"
  echo
  cat "$tmp/solvers.md"
  echo
  echo "# Iteration counts"
  echo
  echo "Command: \`$iterations_cmd\`"
  echo
  cat "$tmp/iterations.md"
  echo
  echo "# Scaling with the horizon"
  echo
  echo "Command: \`$scaling_cmd\`"
  echo
  cat "$tmp/scaling.md"
  echo
  echo "# synth build of the cars"
  echo
  echo "Command: \`SPEC=spec/full_car.toml verify/scripts/synth_time.sh\` (and the other two cars): the wall time of"
  echo "\`synth build SPEC\` (parse, validate, synthesize, emit, format, write), release build."
  echo
  echo "$synth_times"
  echo "# Code size on a Cortex-M4F"
  echo
  echo "Command: \`verify/scripts/code_size.sh\` (bytes, \`thumbv7em-none-eabihf\`, release, fat LTO)."
  echo
  echo "$code_size"
} >"$tmp/BENCHMARKS.md"
mv "$tmp/BENCHMARKS.md" "$root/BENCHMARKS.md"
echo "benchmarks.sh: wrote $root/BENCHMARKS.md" >&2
