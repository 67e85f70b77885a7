#!/usr/bin/env bash
# The accuracy/cost frontier of the physics settings (substeps = physics.solver_iterations,
# Gauss-Seidel sweeps per substep = physics.pgs_iterations): instructions per physics step from
# callgrind (benches/step_instructions.sh, load-independent), then each setting's accuracy
# (examples/frontier.rs: the cable leg's free swing against its RK4 model, the six-bars' loop
# gaps), written to OUT/frontier.csv and OUT/frontier_<robot>.png.
#
#   benches/frontier.sh [OUT]      # default docs/perf
set -euo pipefail
cd "$(dirname "$0")/.."
out="${1:-docs/perf}"
mkdir -p "$out"
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
echo "robot,substeps,sweeps,instructions" > "$tmp/instr.csv"
point() { # robot scenario substeps sweeps
  local n
  n="$(PROFILE_SET="physics.solver_iterations=$3 physics.pgs_iterations=$4" \
    benches/step_instructions.sh "$2" | tail -1 | awk '{print $3}')"
  echo "$1,$3,$4,$n" >> "$tmp/instr.csv"
  echo "$1 $3 x $4: $n instructions per step" >&2
}
for n in 2 3 4 5 6; do point cable_leg scenarios/cable_leg_passive.toml "$n" 1; done
for ns in "6 1" "5 1" "4 1" "3 1" "4 2" "3 2" "3 3" "2 4" "2 6" "2 8" "2 10"; do
  set -- $ns; point sixbar scenarios/sixbar_passive.toml "$1" "$2"
done
for ns in "7 1" "6 1" "4 1" "3 4" "2 6" "2 8" "2 10" "2 12"; do
  set -- $ns; point sixbar_bilateral scenarios/sixbar_bilateral_passive.toml "$1" "$2"
done
cargo run --release --quiet --example frontier -- "$tmp/instr.csv" "$out"
