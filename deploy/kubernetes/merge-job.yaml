# After vkwave-render completes: merge its 16 tiles into one image. vkwave
# merge refuses a missing, overlapping or mismatched tile and names it.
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
            - vkwave merge /out/frame.exr /out/tile-*.exr && vkwave merge /out/frame.png /out/tile-*.exr
          volumeMounts:
            - name: out
              mountPath: /out
      volumes:
        - name: out
          persistentVolumeClaim:
            claimName: vkwave-output
