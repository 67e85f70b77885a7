#!/usr/bin/env bash
# A rehabsim sweep as a Slurm array job: each array task runs one shard of the grid.
#   sbatch --array=0-15 scripts/slurm/sweep.sbatch scenarios/sweep_cable_leg_gains.toml sweep/
# then, when every task has finished (or with --partial while they run):
#   rehabsim sweep-merge sweep/ --out sweep_all/
# Adapt the #SBATCH lines and the environment line to your site. The shard count is the
# array's (SLURM_ARRAY_TASK_COUNT); arrays starting at 1 work too (SLURM_ARRAY_TASK_MIN).
#SBATCH --job-name=rehabsim-sweep
#SBATCH --cpus-per-task=2
#SBATCH --time=01:00:00
#SBATCH --output=rehabsim-sweep-%A_%a.out
set -euo pipefail

if [[ $# -lt 2 ]]; then
  echo "usage: sbatch --array=0-(N-1) $0 SWEEP_OR_SCENARIO OUT_DIR [extra sweep arguments]" >&2
  exit 2
fi
sweep="$1"
out="$2"
shift 2

# Site-specific: load a module or enter a container that provides the rehabsim binary, e.g.
#   module load rehabsim     or     alias rehabsim='apptainer exec rehabsim.sif rehabsim'
REHABSIM="${REHABSIM:-rehabsim}"

"$REHABSIM" sweep "$sweep" --out "$out" --shard env --jobs "${SLURM_CPUS_PER_TASK:-1}" "$@"
