# Sourced by the farm scripts (slurm/submit.sh, kubernetes/run.sh,
# local/run_local.sh): their shared arguments, SCENE TILES [vkwave render
# options...], into $scene, $tiles, the array opts (the render options
# less --frames), $first and $last (the --frames A..B range, empty
# without one) and $frames (how many); $out (VKWAVE_OUT, default
# ./vkwave-out) and $vk (VKWAVE, default vkwave on PATH). $farm names the
# script in errors.
farm_usage() { echo "usage: $farm SCENE TILES [vkwave render options...]" >&2; exit 2; }
[ $# -ge 2 ] || farm_usage
scene=$1 tiles=$2
shift 2
case $tiles in '' | *[!0-9]* | 0) echo "$farm: TILES must be a positive integer, not '$tiles'" >&2; exit 2 ;; esac
opts=() first="" last="" range=""
while [ $# -gt 0 ]; do
  case $1 in
    --frames) [ $# -ge 2 ] || farm_usage; range=$2; shift 2 ;;
    --frames=*) range=${1#--frames=}; shift ;;
    -o | --output | --output=* | --tile | --tile=* | --frame | --frame=*)
      echo "$farm: each task sets -o, --tile and --frame itself; leave out '$1'" >&2; exit 2 ;;
    *) opts+=("$1"); shift ;;
  esac
  if [ -n "$range" ]; then
    first=${range%%..*} last=${range##*..}
    case "$first$last" in '' | *[!0-9]*) echo "$farm: --frames takes A..B, not '$range'" >&2; exit 2 ;; esac
    [ "$last" -ge "$first" ] || { echo "$farm: --frames $range ends before it starts" >&2; exit 2; }
    range=""
  fi
done
frames=1
if [ -n "$first" ]; then frames=$((last - first + 1)); fi
out=${VKWAVE_OUT:-$PWD/vkwave-out}
vk=${VKWAVE:-vkwave}
