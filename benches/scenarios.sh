#!/usr/bin/env bash
# Every bundled scenario through the release binary, as a user runs it (`rehabsim run`, or
# `rehabsim validate` for validate_*), each writing its .rrd: the least and the median wall time
# of RUNS runs
# (default 5; the whole process, measured with bash's EPOCHREALTIME), the real-time factor
# (scenario.duration_s over the median), the .rrd's size and the peak resident memory
# (/usr/bin/time -v's "Maximum resident set size", the largest of the runs). Prints a markdown
# table. Usage: benches/scenarios.sh [SCENARIO.toml ...]   (default: every bundled scenario;
# RUNS=9 benches/scenarios.sh for more runs)
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release --quiet
bin="${CARGO_TARGET_DIR:-target}/release/rehabsim"
runs="${RUNS:-5}"
out="$(mktemp -d)"
trap 'rm -rf "$out"' EXIT

echo "| scenario | command | simulated | wall, least / median of $runs | real-time factor | .rrd | peak memory |"
echo "|---|---|---|---|---|---|---|"
if [ "$#" = 0 ]; then set -- scenarios/*.toml; fi
for file in "$@"; do
  name="$(basename "$file" .toml)"
  # A file without a [scenario] (the six-bar's training grid) is not a run.
  grep -q '^\[scenario\]' "$file" || continue
  case "$name" in
    sweep_*) continue ;;
    validate_*) cmd=validate ;;
    *) cmd=run ;;
  esac
  duration="$(awk -F= '/^duration_s[ =]/ { gsub(/[ \t]/, "", $2); print $2; exit }' "$file")"
  walls=()
  peak_kb=0
  for _ in $(seq "$runs"); do
    start="$EPOCHREALTIME"
    /usr/bin/time -v -o "$out/time" "$bin" "$cmd" "$file" --rrd "$out/r.rrd" > /dev/null
    end="$EPOCHREALTIME"
    walls+=("$(awk -v a="$start" -v b="$end" 'BEGIN { printf "%.4f", b - a }')")
    kb="$(awk -F: '/Maximum resident set size/ { gsub(/ /, "", $2); print $2 }' "$out/time")"
    if (( kb > peak_kb )); then peak_kb="$kb"; fi
  done
  sorted="$(printf '%s\n' "${walls[@]}" | sort -g)"
  least="$(head -n 1 <<< "$sorted")"
  median="$(awk '{ a[NR] = $1 } END { print a[int((NR + 1) / 2)] }' <<< "$sorted")"
  size="$(stat -c %s "$out/r.rrd")"
  awk -v n="$name" -v c="$cmd" -v d="$duration" -v l="$least" -v w="$median" -v s="$size" -v m="$peak_kb" 'BEGIN {
    printf "| %s | %s | %g s | %.0f / %.0f ms | %.0f× | %.2f MB | %.0f MB |\n", n, c, d, 1000 * l, 1000 * w, d / w, s / 1e6, m / 1024
  }'
done
