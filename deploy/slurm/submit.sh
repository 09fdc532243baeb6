#!/usr/bin/env bash
# Queues the tile array, then the merge, which runs once every task is done.
set -euo pipefail
cd "$(dirname "$0")"
array=$(sbatch --parsable render.sbatch)
sbatch --dependency="afterok:${array}" merge.sbatch
