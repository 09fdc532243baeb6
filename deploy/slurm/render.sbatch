#!/usr/bin/env bash
# One task of a render array queued by submit.sh: task k renders tile
# k % VKWAVE_TILES (of frame VKWAVE_FIRST_FRAME + k / VKWAVE_TILES for an
# animation) of VKWAVE_SCENE with the render options it is given, into the
# shared folder VKWAVE_OUT. A render that fails (killed, out of memory, a
# device lost) is retried up to VKWAVE_RETRIES times in the task: a tile's
# pixels depend on nothing else, so a retry writes the same bits, and
# vkwave writes its output under a temporary name, so a killed attempt
# leaves no tile behind. --requeue also puts the task back in the queue
# when its node fails.
#SBATCH --job-name=vkwave-render
#SBATCH --cpus-per-task=2
#SBATCH --mem=2G
#SBATCH --time=04:00:00
#SBATCH --requeue
set -uo pipefail
: "${VKWAVE_SCENE:?queue this with submit.sh}" "${VKWAVE_TILES:?queue this with submit.sh}"
k=${SLURM_ARRAY_TASK_ID:?an array task}
tile=$((k % VKWAVE_TILES))
out=$VKWAVE_OUT
frame=()
if [ -n "${VKWAVE_FIRST_FRAME:-}" ]; then
  f=$((VKWAVE_FIRST_FRAME + k / VKWAVE_TILES))
  out=$(printf '%s/frame-%04d' "$VKWAVE_OUT" "$f")
  frame=(--frame "$f")
fi
mkdir -p "$out"
attempts=$((1 + ${VKWAVE_RETRIES:-2}))
for ((a = 1; a <= attempts; a++)); do
  "${VKWAVE:-vkwave}" render "$VKWAVE_SCENE" "$@" "${frame[@]}" \
    --tile "$tile/$VKWAVE_TILES" -o "$out/tile-$tile.exr"
  rc=$?
  [ "$rc" -eq 0 ] && exit 0
  echo "vkwave-task $k: attempt $a of $attempts failed (exit $rc)" >&2
done
exit "$rc"
