#!/usr/bin/env bash
# The cable leg's passive mode (scenarios/cable_leg_passive.toml, 20 s) in Python over MuJoCo
# (benches/peer/cable_leg_mujoco.py) against rehabsim's `run`, with and without its .rrd: the
# least of RUNS (default 7) whole-process wall times of each (hyperfine when installed, else a
# bash loop on EPOCHREALTIME), the ratios, and both sides' tracking errors.
#
# Usage: benches/peer/run.sh
#   REHABSIM     rehabsim binary (default target/release/rehabsim; build it with
#                `cargo build --release`)
#   PEER_VENV    the peer's venv (default ~/.cache/rehabsim-peer-venv; made from
#                benches/peer/requirements.txt when missing)
#   RUNS         runs of each command (default 7)
# Optional, not in CI.
set -euo pipefail
cd "$(dirname "$0")/../.."
bin="${REHABSIM:-target/release/rehabsim}"
venv="${PEER_VENV:-$HOME/.cache/rehabsim-peer-venv}"
runs="${RUNS:-7}"
scenario=scenarios/cable_leg_passive.toml
[[ -x "$bin" ]] || { echo "no rehabsim binary at $bin (set REHABSIM, or cargo build --release)" >&2; exit 1; }
if [[ ! -x "$venv/bin/python" ]]; then
  python3 -m venv "$venv"
  "$venv/bin/pip" install --quiet -r benches/peer/requirements.txt
fi
py="$venv/bin/python"
out="$(mktemp -d)"
trap 'rm -rf "$out"' EXIT

peer=("$py" benches/peer/cable_leg_mujoco.py)
rrd=("$bin" run "$scenario" --rrd "$out/x.rrd")
no_rrd=("$bin" run "$scenario" --no-rrd)

# least NAME CMD...: the least wall time of $runs runs of CMD, in ms.
least() {
  local name="$1"; shift
  if command -v hyperfine > /dev/null; then
    hyperfine -N --warmup 1 --runs "$runs" --export-json "$out/$name.json" "$*" > /dev/null 2>&1
    "$py" -c 'import json, sys; r = json.load(open(sys.argv[1])); print(round(min(r["results"][0]["times"]) * 1e3))' \
      "$out/$name.json"
  else
    "$@" > /dev/null
    local best=""
    for _ in $(seq "$runs"); do
      local start="$EPOCHREALTIME"
      "$@" > /dev/null
      local end="$EPOCHREALTIME"
      best="$(awk -v a="$start" -v b="$end" -v m="$best" 'BEGIN { t = (b - a) * 1e3; if (m == "" || t < m) m = t; printf "%.0f", m }')"
    done
    echo "$best"
  fi
}

echo "machine: $(nproc)-core $(uname -m), $(awk -F': ' '/model name/ { print $2; exit }' /proc/cpuinfo)"
echo "load before: $(cut -d' ' -f1-3 /proc/loadavg)"
echo
echo "== the peer (one run): $("$py" -c 'import mujoco; print("mujoco", mujoco.__version__)')"
"${peer[@]}" --floor | sed 's/^/   /'
echo "== rehabsim (one run, --no-rrd)"
"${no_rrd[@]}" | grep -E '^\| (rms_err|ss_max_abs_err)_(thigh|knee|shank_abs)_deg |^\| (case_switches|peak_force)' | sed 's/^/   /'
echo

t_peer="$(least peer "${peer[@]}")"
t_rrd="$(least rrd "${rrd[@]}")"
t_no="$(least no_rrd "${no_rrd[@]}")"
echo "whole process, least of $runs (load after: $(cut -d' ' -f1-3 /proc/loadavg)):"
echo "| what | wall | peer / this |"
echo "|---|---|---|"
echo "| peer: Python + MuJoCo RK4 | $t_peer ms | 1 |"
awk -v p="$t_peer" -v t="$t_rrd" 'BEGIN { printf "| rehabsim run, .rrd written | %d ms | %.1f |\n", t, p / t }'
awk -v p="$t_peer" -v t="$t_no" 'BEGIN { printf "| rehabsim run --no-rrd | %d ms | %.1f |\n", t, p / t }'
