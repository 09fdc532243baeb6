#!/usr/bin/env bash
# The farm procedure on one machine, with the same parameters as
# deploy/slurm/submit.sh: every work unit (a tile, or a frame's tile with
# --frames A..B) as a local process, TILES at a time, then each frame's
# merge.
#   deploy/local/run_local.sh SCENE TILES [vkwave render options...]
# VKWAVE_OUT is the output folder (default ./vkwave-out: frame.exr / .png,
# or frame-FFFF.exr / .png per frame), VKWAVE the binary (default vkwave).
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
farm=run_local.sh
# shellcheck source=../farm-args.sh
source "$here/../farm-args.sh"
mkdir -p "$out/logs"
for ((f = 0; f < frames; f++)); do
  dir=$out name=frame frame=()
  if [ -n "$first" ]; then
    name=$(printf 'frame-%04d' $((first + f)))
    dir=$out/$name frame=(--frame $((first + f)))
    mkdir -p "$dir"
  fi
  pids=()
  for ((t = 0; t < tiles; t++)); do
    "$vk" render "$scene" "${opts[@]}" "${frame[@]}" --tile "$t/$tiles" \
      -o "$dir/tile-$t.exr" 2>"$out/logs/render-$name-$t.log" &
    pids+=($!)
  done
  for p in "${pids[@]}"; do
    wait "$p" || { echo "run_local.sh: a tile of $name failed (logs in $out/logs)" >&2; exit 1; }
  done
  "$vk" merge "$out/$name.exr" "$dir"/tile-*.exr
  "$vk" merge "$out/$name.png" "$dir"/tile-*.exr
done
