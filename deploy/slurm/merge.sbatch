#!/usr/bin/env bash
# Merges one frame's tiles (queued by submit.sh with afterok on exactly
# those tasks): DIR/tile-*.exr into STEM.exr and STEM.png. vkwave merge
# refuses a missing, overlapping or mismatched tile and names it.
#   merge.sbatch DIR STEM
#SBATCH --job-name=vkwave-merge
#SBATCH --cpus-per-task=1
#SBATCH --mem=4G
#SBATCH --time=00:30:00
set -euo pipefail
dir=${1:?usage: merge.sbatch DIR STEM} stem=${2:?usage: merge.sbatch DIR STEM}
vk=${VKWAVE:-vkwave}
"$vk" merge "$stem.exr" "$dir"/tile-*.exr
"$vk" merge "$stem.png" "$dir"/tile-*.exr
