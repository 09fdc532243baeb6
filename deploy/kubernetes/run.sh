#!/usr/bin/env sh
# Renders the tiles as an Indexed Job, waits for all of them, then merges.
set -eu
cd "$(dirname "$0")"
kubectl apply -f output-pvc.yaml
kubectl delete job vkwave-render vkwave-merge --ignore-not-found
kubectl apply -f render-job.yaml
kubectl wait --for=condition=complete --timeout=24h job/vkwave-render
kubectl apply -f merge-job.yaml
kubectl wait --for=condition=complete --timeout=1h job/vkwave-merge
