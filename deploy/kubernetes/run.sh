#!/usr/bin/env bash
# Renders on Kubernetes: an Indexed Job of tiles (frames x tiles for an
# animation), then a merge Job once every index is done.
#
#   deploy/kubernetes/run.sh SCENE TILES [vkwave render options...]
#
# The same parameters as deploy/slurm/submit.sh: SCENE a built-in scene or
# a scene file (staged with every file it reads, `vkwave stage`, onto the
# output volume under /out/scene through a short-lived pod); `--frames A..B`
# renders frames A to B, each merged into /out/frame-FFFF.exr / .png, else
# /out/frame.exr / .png. The pods set -o, --tile and --frame themselves.
#
# Environment: VKWAVE_IMAGE (default vkwave:latest), VKWAVE_PARALLELISM
# (pods at once, default TILES), VKWAVE_RETRIES (retries of a failed index,
# backoffLimitPerIndex, default 2), VKWAVE_CPU / VKWAVE_MEMORY (per pod,
# default 2 / 2Gi), VKWAVE (the local binary that stages, default vkwave),
# VKWAVE_K8S_PRINT=1 (print the manifests and apply nothing).
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
farm=run.sh
# shellcheck source=../farm-args.sh
source "$here/../farm-args.sh"
image=${VKWAVE_IMAGE:-vkwave:latest}
print=${VKWAVE_K8S_PRINT:-0}

# A YAML double-quoted scalar.
q() {
  local s=${1//\\/\\\\}
  s=${s//\"/\\\"}
  printf '"%s"' "$s"
}

# Where the pods read the scene.
pod_scene=$scene
staged=""
if [ -f "$scene" ]; then
  staged=$(mktemp -d)
  trap 'rm -rf "$staged"' EXIT
  rel=$("$vk" stage "$scene" "$staged/scene")
  pod_scene=/out/scene/${rel#"$staged"/scene/}
fi

# The render pods' script: no "$(" in it, which Kubernetes would take for a
# variable reference in args.
task='k=$JOB_COMPLETION_INDEX
t=`expr $k % $VKWAVE_TILES`
out=/out
if [ -n "$VKWAVE_FIRST_FRAME" ]; then
  f=`expr $VKWAVE_FIRST_FRAME + $k / $VKWAVE_TILES`
  out=/out/`printf frame-%04d $f`
  set -- "$@" --frame $f
fi
mkdir -p $out
exec vkwave render "$@" --tile $t/$VKWAVE_TILES -o $out/tile-$t.exr'
merge='if [ -n "$VKWAVE_FIRST_FRAME" ]; then
  for d in /out/frame-*/; do
    n=${d%/}
    vkwave merge $n.exr $n/tile-*.exr && vkwave merge $n.png $n/tile-*.exr || exit 1
  done
else
  vkwave merge /out/frame.exr /out/tile-*.exr && vkwave merge /out/frame.png /out/tile-*.exr
fi'

indent() { sed 's/^/              /'; }

# The output volume at /out: a container's mount (indented by $1) and the
# pod's volume (by $2).
volume() {
  cat <<EOF
$1volumeMounts:
$1  - name: out
$1    mountPath: /out
$2volumes:
$2  - name: out
$2    persistentVolumeClaim:
$2      claimName: vkwave-output
EOF
}

render_job() {
  cat <<EOF
# The tiles as an Indexed Job (made by deploy/kubernetes/run.sh): pod k
# renders tile k % $tiles (of frame first + k / $tiles for an animation)
# into the shared volume. A failed pod is retried (backoffLimitPerIndex)
# and renders the same bits: a tile's pixels depend on nothing else.
apiVersion: batch/v1
kind: Job
metadata:
  name: vkwave-render
  labels:
    app: vkwave
spec:
  completionMode: Indexed
  completions: $((frames * tiles))
  parallelism: ${VKWAVE_PARALLELISM:-$tiles}
  backoffLimitPerIndex: ${VKWAVE_RETRIES:-2}
  template:
    metadata:
      labels:
        app: vkwave
    spec:
      restartPolicy: Never
      containers:
        - name: render
          image: $image
          command: ["sh", "-c"]
          args:
            - |
$(printf '%s\n' "$task" | indent)
            - vkwave-task
            - $(q "$pod_scene")
EOF
  for o in "${opts[@]}"; do echo "            - $(q "$o")"; done
  cat <<EOF
          env:
            - name: VKWAVE_TILES
              value: "$tiles"
            - name: VKWAVE_FIRST_FRAME
              value: "$first"
          resources:
            requests:
              cpu: $(q "${VKWAVE_CPU:-2}")
              memory: $(q "${VKWAVE_MEMORY:-2Gi}")
EOF
  volume "          " "      "
}

merge_job() {
  cat <<EOF
# After vkwave-render completes (made by deploy/kubernetes/run.sh): each
# frame's tiles into one image. vkwave merge refuses a missing,
# overlapping or mismatched tile and names it.
apiVersion: batch/v1
kind: Job
metadata:
  name: vkwave-merge
  labels:
    app: vkwave
spec:
  completions: 1
  backoffLimit: 1
  template:
    metadata:
      labels:
        app: vkwave
    spec:
      restartPolicy: Never
      containers:
        - name: merge
          image: $image
          command: ["sh", "-c"]
          args:
            - |
$(printf '%s\n' "$merge" | indent)
          env:
            - name: VKWAVE_FIRST_FRAME
              value: "$first"
EOF
  volume "          " "      "
}

# A pod that holds the volume while the staged scene is copied onto it.
stage_pod() {
  cat <<EOF
apiVersion: v1
kind: Pod
metadata:
  name: vkwave-stage
  labels:
    app: vkwave
spec:
  restartPolicy: Never
  containers:
    - name: stage
      image: $image
      command: ["sleep", "3600"]
EOF
  volume "      " "  "
}

if [ "$print" = 1 ]; then
  cat "$here/output-pvc.yaml"
  if [ -n "$staged" ]; then echo "---"; stage_pod; fi
  echo "---"; render_job
  echo "---"; merge_job
  exit 0
fi
kubectl apply -f "$here/output-pvc.yaml"
kubectl delete job vkwave-render vkwave-merge --ignore-not-found
if [ -n "$staged" ]; then
  kubectl delete pod vkwave-stage --ignore-not-found
  stage_pod | kubectl apply -f -
  kubectl wait --for=condition=Ready --timeout=10m pod/vkwave-stage
  kubectl exec vkwave-stage -- rm -rf /out/scene
  kubectl cp "$staged/scene" vkwave-stage:/out/scene
  kubectl delete pod vkwave-stage
fi
render_job | kubectl apply -f -
kubectl wait --for=condition=complete --timeout=24h job/vkwave-render
merge_job | kubectl apply -f -
kubectl wait --for=condition=complete --timeout=1h job/vkwave-merge
