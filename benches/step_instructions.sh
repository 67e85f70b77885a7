#!/usr/bin/env bash
# Instructions per physics step (inside `World::step`: rapier's step and the loads' reset),
# counted by valgrind's callgrind, which does not move with the machine's load.
#
#   benches/step_instructions.sh [SCENARIO.toml ...]    # default: the robots' reference runs
#
# Each scenario runs 5 simulated seconds through `examples/profile_cosim` (its controller,
# sensors and loads, no recording); the figure is the instructions executed inside
# `rehabsim::physics::World::step` (inclusive) divided by the number of calls to it.
# Extra settings go through PROFILE_SET, e.g. PROFILE_SET="physics.solver_iterations=2".
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release --quiet --example profile_cosim
bin="$(cd "${CARGO_TARGET_DIR:-target}" && pwd)/release/examples/profile_cosim"
if [ "$#" = 0 ]; then
  set -- scenarios/cable_leg_passive.toml scenarios/sixbar_empty.toml scenarios/sixbar_passive.toml \
    scenarios/romres_passive.toml
fi
tmp="$(mktemp -d)"
printf '%-44s %8s %12s\n' scenario steps instr/step
for f in "$@"; do
  out="$tmp/cg.out"
  valgrind --tool=callgrind --callgrind-out-file="$out" --compress-strings=no --compress-pos=no \
    "$bin" "$f" ${PROFILE_SET:-} \
    > "$tmp/log" 2>&1 || { cat "$tmp/log"; exit 1; }
  # Inclusive cost of World::step and its number of calls, from the call arcs into it.
  read -r steps incl < <(awk '
    /^fn=/ { cur = $0 }
    /^cfn=/ { target = $0; next }
    /^calls=/ { getline costline; if (target ~ /rehabsim::physics::World::step$/) {
        split($0, c, /[= ]/); calls += c[2]; split(costline, k, " "); incl += k[2] } }
    END { printf "%d %d\n", calls, incl }' "$out")
  printf '%-44s %8d %12.0f\n' "$(basename "$f" .toml)" "$steps" "$(echo "$incl / $steps" | bc -l)"
done
rm -rf "$tmp"
