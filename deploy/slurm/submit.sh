#!/usr/bin/env bash
# Queues a render on Slurm: a job array of tiles (frames x tiles for an
# animation), then one merge per frame, each waiting (afterok) for its own
# frame's tiles only.
#
#   deploy/slurm/submit.sh SCENE TILES [vkwave render options...]
#
# SCENE is a built-in scene name or a scene file; a file is staged (with
# every buffer, image and included file it reads: `vkwave stage`) into
# $VKWAVE_OUT/scene, where the tasks read it (VKWAVE_STAGE=0: the tasks
# read SCENE where it is). `--frames A..B` among the options renders frames
# A to B: (B - A + 1) x TILES tasks, and frame F merged into
# $VKWAVE_OUT/frame-FFFF.exr / .png as soon as its tiles are done; without
# it the frame is $VKWAVE_OUT/frame.exr / .png. The tasks set -o, --tile
# and --frame themselves.
#
# Environment: VKWAVE_OUT (shared output folder, default ./vkwave-out),
# VKWAVE (the binary the tasks run, default vkwave on PATH), VKWAVE_RETRIES
# (renders a failed task retries, default 2), VKWAVE_SBATCH (more sbatch
# options for every job, e.g. "--partition=gpu --cpus-per-task=8").
# Prints the array's job id and the merges' on stdout, one per line.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
farm=submit.sh
# shellcheck source=../farm-args.sh
source "$here/../farm-args.sh"
mkdir -p "$out/logs"
out=$(cd "$out" && pwd)

# The scene where the tasks read it.
if [ "${VKWAVE_STAGE:-1}" != 0 ]; then
  scene=$("$vk" stage "$scene" "$out/scene")
fi
# The options go to every task as its arguments; sbatch exports this
# environment (VKWAVE_*, the device and shader-cache settings) to them.
export VKWAVE="$vk" VKWAVE_OUT="$out" VKWAVE_SCENE="$scene" VKWAVE_TILES="$tiles"
export VKWAVE_FIRST_FRAME="$first" VKWAVE_RETRIES="${VKWAVE_RETRIES:-2}"
# shellcheck disable=SC2086 # VKWAVE_SBATCH is a list of options
array=$(sbatch --parsable ${VKWAVE_SBATCH:-} --array="0-$((frames * tiles - 1))" \
  --output="$out/logs/render-%A_%a.log" "$here/render.sbatch" "${opts[@]}")
array=${array%%;*}
echo "$array"
for ((f = 0; f < frames; f++)); do
  if [ -n "$first" ]; then
    name=$(printf 'frame-%04d' $((first + f)))
    deps=""
    for ((t = 0; t < tiles; t++)); do deps+=":${array}_$((f * tiles + t))"; done
    dep="afterok$deps" dir="$out/$name"
  else
    name=frame dep="afterok:${array}" dir="$out"
  fi
  # shellcheck disable=SC2086
  merge=$(sbatch --parsable ${VKWAVE_SBATCH:-} --dependency="$dep" \
    --output="$out/logs/merge-$name-%j.log" "$here/merge.sbatch" "$dir" "$out/$name")
  echo "${merge%%;*}"
done
