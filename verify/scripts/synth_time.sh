#!/usr/bin/env bash
# Wall time of `synth build spec/vehicle.toml` (parse, validate, synthesize, emit, format, write).
#
# Builds the release `synth`, then times it with hyperfine (apt-get install -y hyperfine) or,
# without hyperfine, with a plain loop. The module is written into a scratch copy of
# generated/src (the checked-in files are not touched); the previous output is deleted before
# every run, so each run writes the file. Extra arguments go to hyperfine.
set -euo pipefail
root="$(cd "$(dirname "$0")/../.." && pwd)"
cd "$root"
# shellcheck source=cargo_paths.sh
source verify/scripts/cargo_paths.sh
spec="${SPEC:-spec/vehicle.toml}"
synth="$(cargo_executable synth -q --release -p synth)"
out="$(mktemp -d)"
trap 'rm -rf "$out"' EXIT
cp generated/src/lib.rs "$out/"
name="$(basename "$spec" .toml)"
cmd="$synth build $spec --out-dir $out"
if command -v hyperfine >/dev/null; then
  hyperfine --warmup 3 --min-runs 30 --prepare "rm -f $out/$name.rs" --export-markdown /dev/stdout "$@" "$cmd"
else
  runs=30
  start=$(date +%s%N)
  for _ in $(seq "$runs"); do rm -f "$out/$name.rs"; $cmd 2>/dev/null; done
  end=$(date +%s%N)
  echo "synth build $spec: mean $(( (end - start) / runs / 1000000 )) ms over $runs runs"
fi
