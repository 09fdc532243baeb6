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
          image: vkwave:latest
          command: ["sh", "-c"]
          args:
            - |
              if [ -n "$VKWAVE_FIRST_FRAME" ]; then
                for d in /out/frame-*/; do
                  n=${d%/}
                  vkwave merge $n.exr $n/tile-*.exr && vkwave merge $n.png $n/tile-*.exr || exit 1
                done
              else
                vkwave merge /out/frame.exr /out/tile-*.exr && vkwave merge /out/frame.png /out/tile-*.exr
              fi
          env:
            - name: VKWAVE_FIRST_FRAME
              value: ""
          volumeMounts:
            - name: out
              mountPath: /out
      volumes:
        - name: out
          persistentVolumeClaim:
            claimName: vkwave-output
