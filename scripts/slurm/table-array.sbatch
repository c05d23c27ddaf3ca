#!/usr/bin/env bash
# One shard of every phase per array task: `skyhaul table --shard $SLURM_ARRAY_TASK_ID/N`.
# Submit with --array=0-(N-1) and SHARDS=N (scripts/slurm/submit.sh does both and queues
# merge.sbatch after it); see docs/DESIGN.md "Tables at scale".
#
#   SCENARIO   `paper` or a TOML file (default: paper)
#   SHARDS     N, the number of shards; must equal the array's size
#   OUT        the run's folder, on a file system every node sees; shards go to $OUT/shards
#   SKYHAUL    the skyhaul binary (default: skyhaul on PATH)
#   BACKEND    cpu, gpu or auto (default: cpu)
#SBATCH --job-name=skyhaul-shard
#SBATCH --cpus-per-task=1
#SBATCH --output=skyhaul-shard-%A_%a.out
set -euo pipefail
: "${SHARDS:?set SHARDS to the number of shards, the size of the array}"
: "${OUT:?set OUT to the output folder, shared by every node}"
: "${SLURM_ARRAY_TASK_ID:?submit this script as a job array: sbatch --array=0-$((SHARDS - 1))}"
if (( SLURM_ARRAY_TASK_ID >= SHARDS )); then
  echo "array task $SLURM_ARRAY_TASK_ID is not a shard of SHARDS=$SHARDS: use --array=0-$((SHARDS - 1))" >&2
  exit 2
fi
# rayon uses the cores Slurm gave the task, not the node's.
export RAYON_NUM_THREADS="${SLURM_CPUS_PER_TASK:-1}"
exec "${SKYHAUL:-skyhaul}" table --scenario "${SCENARIO:-paper}" --all-phases \
  --backend "${BACKEND:-cpu}" --shard "$SLURM_ARRAY_TASK_ID/$SHARDS" --out "$OUT/shards"
