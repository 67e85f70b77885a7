#!/usr/bin/env bash
# Runs each fuzz target for the given number of seconds (default 600), seeded from the bundled
# scenarios and URDFs. Needs `cargo install cargo-fuzz`; on a stable toolchain it uses
# RUSTC_BOOTSTRAP=1 for libFuzzer's flags. Not part of CI.
#   fuzz/run.sh [SECONDS] [TARGET...]
set -euo pipefail
cd "$(dirname "$0")/.."
secs=${1:-600}; shift || true
targets=("$@"); [ ${#targets[@]} -gt 0 ] || targets=(scenario urdf)
mkdir -p fuzz/corpus/scenario fuzz/corpus/urdf
cp -n scenarios/*.toml fuzz/corpus/scenario/ 2>/dev/null || true
cp -n urdf/*.urdf fuzz/corpus/urdf/ 2>/dev/null || true
for t in "${targets[@]}"; do
  echo "== fuzzing $t for $secs s"
  RUSTC_BOOTSTRAP=1 cargo fuzz run --sanitizer none "$t" "fuzz/corpus/$t" -- \
    -max_total_time="$secs" -print_final_stats=1 -max_len=8192
done
