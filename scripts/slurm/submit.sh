#!/usr/bin/env bash
# Queues a sharded table run on Slurm: the job array of table-array.sbatch (one task per
# shard), then merge.sbatch once every task has succeeded (afterok).
#   scripts/slurm/submit.sh SCENARIO SHARDS OUT [sbatch options for both jobs...]
# SKYHAUL, BACKEND and FORMAT pass through to the jobs (see the two scripts).
set -euo pipefail
if (( $# < 3 )); then
  echo "usage: $0 SCENARIO SHARDS OUT [sbatch options...]" >&2
  exit 2
fi
scenario=$1 shards=$2 out=$3
shift 3
if ! [[ $shards =~ ^[1-9][0-9]*$ ]]; then
  echo "SHARDS $shards: expected an integer >= 1" >&2
  exit 2
fi
here=$(cd "$(dirname "$0")" && pwd)
mkdir -p "$out"
out=$(cd "$out" && pwd)
[[ $scenario == paper ]] || scenario=$(cd "$(dirname "$scenario")" && pwd)/$(basename "$scenario")
array=$(SCENARIO=$scenario SHARDS=$shards OUT=$out sbatch --parsable --export=ALL \
  --array="0-$((shards - 1))" --chdir="$out" "$@" "$here/table-array.sbatch")
array=${array%%;*}
merge=$(OUT=$out sbatch --parsable --export=ALL --dependency="afterok:$array" \
  --chdir="$out" "$@" "$here/merge.sbatch")
echo "array job $array (shards 0-$((shards - 1))), merge job $merge (afterok:$array); tables in $out/tables"
