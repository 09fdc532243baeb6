#!/usr/bin/env bash
# One frame in 16 row-band tiles as a Slurm job array: task k renders tile
# k/16 into the shared directory $VKWAVE_OUT. Submit with submit.sh, which
# queues the merge behind the whole array.
#SBATCH --job-name=vkwave-render
#SBATCH --array=0-15
#SBATCH --cpus-per-task=2
#SBATCH --mem=2G
#SBATCH --time=04:00:00
#SBATCH --output=vkwave-render-%A_%a.log
set -euo pipefail
OUT=${VKWAVE_OUT:-$PWD/out}
mkdir -p "$OUT"
VKWAVE=${VKWAVE:-vkwave}
"$VKWAVE" render cornell --integrator path --width 3840 --height 2160 --spp 1024 --seed 1 \
  --tile "${SLURM_ARRAY_TASK_ID}/${SLURM_ARRAY_TASK_COUNT}" \
  -o "$OUT/tile-${SLURM_ARRAY_TASK_ID}.exr"
