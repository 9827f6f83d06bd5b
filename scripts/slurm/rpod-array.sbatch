#!/usr/bin/env bash
# A Slurm job array that runs one rpod experiment in N shards into one shared dataset folder.
#
#   sbatch --array=1-N scripts/slurm/rpod-array.sbatch MANIFEST OUT [RPOD]
#
# Task I runs `rpod run MANIFEST --out OUT --shard I/N --resume`: the N tasks write disjoint parts of
# the same dataset, equal bit for bit to a single run, and a requeued task skips the parts it already
# wrote. The task that writes the last missing part also writes summary.parquet and marks OUT complete.
#SBATCH --job-name=rpod
#SBATCH --cpus-per-task=1
#SBATCH --output=rpod-%A_%a.log
set -euo pipefail
manifest=${1:?usage: sbatch --array=1-N rpod-array.sbatch MANIFEST OUT [RPOD]}
out=${2:?usage: sbatch --array=1-N rpod-array.sbatch MANIFEST OUT [RPOD]}
rpod=${3:-rpod}
: "${SLURM_ARRAY_TASK_ID:?run this with sbatch --array}"
: "${SLURM_ARRAY_TASK_COUNT:?run this with sbatch --array}"
exec "$rpod" run "$manifest" --out "$out" --quiet --resume \
  --shard "${SLURM_ARRAY_TASK_ID}/${SLURM_ARRAY_TASK_COUNT}" --threads "${SLURM_CPUS_PER_TASK:-1}"
