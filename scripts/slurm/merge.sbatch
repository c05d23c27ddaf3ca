#!/usr/bin/env bash
# The shards of table-array.sbatch merged into the tables a single run gives: queued with
# --dependency=afterok:<array job>, so it starts once every array task has succeeded.
#
#   OUT        the run's folder: reads $OUT/shards, writes $OUT/tables
#   SKYHAUL    the skyhaul binary (default: skyhaul on PATH)
#   FORMAT     csv, parquet or auto (default: auto)
#SBATCH --job-name=skyhaul-merge
#SBATCH --cpus-per-task=1
#SBATCH --output=skyhaul-merge-%j.out
set -euo pipefail
: "${OUT:?set OUT to the folder table-array.sbatch wrote into}"
exec "${SKYHAUL:-skyhaul}" merge "$OUT/shards" --format "${FORMAT:-auto}" --out "$OUT/tables"
