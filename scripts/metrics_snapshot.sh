#!/usr/bin/env bash
# Every bundled scenario's metrics, to check that a change leaves them bit-identical.
#
#   scripts/metrics_snapshot.sh take DIR      # runs each run scenario with --json and --csv and
#                                             # each validate_* scenario with --json, into DIR
#   scripts/metrics_snapshot.sh compare A B   # the JSON files without wall_time_s, the CSV files
#                                             # byte for byte; exit 1 on any difference
#
# Typical use: `take before` on the old commit, `take after` on the new one, `compare before after`.
# Sweeps and training grids (sweep_*, *_training) are not runs and are skipped.
set -euo pipefail
cd "$(dirname "$0")/.."
case "${1:-}" in
  take)
    out="$(mkdir -p "$2" && cd "$2" && pwd)"
    cargo build --release --quiet
    bin="$(cd "${CARGO_TARGET_DIR:-target}" && pwd)/release/rehabsim"
    fail=0
    for f in scenarios/*.toml; do
      n="$(basename "$f" .toml)"
      case "$n" in
        sweep_*|*_training) continue ;;
        validate_*) args=(validate "$f" --no-rrd --json "$out/$n.json") ;;
        *) args=(run "$f" --no-rrd --json "$out/$n.json" --csv "$out/$n.csv") ;;
      esac
      # From a temporary folder: nothing a run writes by a relative path lands in the clone.
      if ! (cd "$(mktemp -d)" && "$bin" "${args[0]}" "$OLDPWD/${args[1]}" "${args[@]:2}") \
        > "$out/$n.txt" 2>&1; then
        echo "FAIL $n (see $out/$n.txt)"; fail=1
      fi
      echo "$n"
    done
    exit "$fail" ;;
  compare)
    a="$2"; b="$3"; rc=0; n_json=0; n_csv=0
    for f in "$a"/*.json "$a"/*.csv; do
      [ -e "$f" ] || continue
      n="$(basename "$f")"
      if [ ! -e "$b/$n" ]; then echo "MISSING $b/$n"; rc=1; continue; fi
      if [ "${n##*.}" = json ]; then
        n_json=$((n_json + 1))
        if ! diff <(grep -v '"wall_time_s"' "$f") <(grep -v '"wall_time_s"' "$b/$n") > /dev/null; then
          echo "DIFF $n"; diff <(grep -v '"wall_time_s"' "$f") <(grep -v '"wall_time_s"' "$b/$n") | head -8 || true; rc=1
        fi
      else
        n_csv=$((n_csv + 1))
        cmp -s "$f" "$b/$n" || { echo "DIFF $n"; rc=1; }
      fi
    done
    [ "$rc" = 0 ] && echo "all identical ($n_json JSON, $n_csv CSV)"
    exit "$rc" ;;
  *)
    sed -n '2,10p' "$0" | sed 's/^# \{0,1\}//'; exit 2 ;;
esac
