# Where cargo puts what it builds, asked of cargo: sourced by the scripts here and by .ci/run,
# so that none of them assumes `target/` (CARGO_TARGET_DIR, `build.target-dir` in a cargo
# config, or a crate outside the workspace with its own target directory all move it).
#
#   cargo_target_dir [MANIFEST]        the target directory of MANIFEST's workspace (default:
#                                      the current one), from `cargo metadata`
#   cargo_executable NAME ARGS...      runs `cargo build ARGS...` and prints the path of the
#                                      executable NAME it built (a bin or an example), from
#                                      cargo's `--message-format=json`
#
# The JSON is read with sed (no jq needed): a path holding a double quote or a backslash is
# unescaped; one holding a newline is not supported.

# Prints the JSON string value of "$1" in the JSON text on standard input, unescaped.
_cargo_json_string() {
  sed -n "s/.*\"$1\":\"\\(\\([^\"\\\\]\\|\\\\.\\)*\\)\".*/\\1/p" | sed 's/\\\(.\)/\1/g'
}

cargo_target_dir() {
  local manifest=()
  [ "$#" -gt 0 ] && manifest=(--manifest-path "$1")
  local dir
  dir="$(cargo metadata --format-version 1 --no-deps "${manifest[@]}" | _cargo_json_string target_directory)"
  [ -n "$dir" ] || { echo "cargo_paths.sh: cargo metadata gave no target_directory" >&2; return 1; }
  printf '%s\n' "$dir"
}

cargo_executable() {
  local name="$1"
  shift
  local json exe
  json="$(cargo build --message-format=json-render-diagnostics "$@")" || return 1
  exe="$(printf '%s\n' "$json" | grep '"executable":"' | _cargo_json_string executable |
    grep -E "(^|/)$name(\\.exe)?\$" | tail -n 1)"
  [ -n "$exe" ] || { echo "cargo_paths.sh: cargo build $* built no executable $name" >&2; return 1; }
  printf '%s\n' "$exe"
}
