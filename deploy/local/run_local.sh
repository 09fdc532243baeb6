#!/usr/bin/env sh
# The cluster procedure on one machine: N tiles as N local processes (what
# the Indexed Job or the Slurm array runs, one per work unit), then the merge.
#   deploy/local/run_local.sh OUT_DIR N SCENE [render options...]
# VKWAVE names the binary (default: vkwave on PATH).
set -eu
out=$1; n=$2; shift 2
vk=${VKWAVE:-vkwave}
mkdir -p "$out"
pids=""
i=0
while [ "$i" -lt "$n" ]; do
  "$vk" render "$@" --tile "$i/$n" -o "$out/tile-$i.exr" 2>"$out/tile-$i.log" &
  pids="$pids $!"
  i=$((i + 1))
done
for p in $pids; do wait "$p"; done
"$vk" merge "$out/frame.exr" "$out"/tile-*.exr
"$vk" merge "$out/frame.png" "$out"/tile-*.exr
