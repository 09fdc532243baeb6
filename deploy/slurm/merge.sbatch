#!/usr/bin/env bash
# Merges the array's tiles (queued by submit.sh with afterok on the array).
#SBATCH --job-name=vkwave-merge
#SBATCH --cpus-per-task=1
#SBATCH --mem=4G
#SBATCH --time=00:30:00
#SBATCH --output=vkwave-merge-%j.log
set -euo pipefail
OUT=${VKWAVE_OUT:-$PWD/out}
VKWAVE=${VKWAVE:-vkwave}
"$VKWAVE" merge "$OUT/frame.exr" "$OUT"/tile-*.exr
"$VKWAVE" merge "$OUT/frame.png" "$OUT"/tile-*.exr
