# One frame in 16 row-band tiles as a Kubernetes Indexed Job: pod k gets
# JOB_COMPLETION_INDEX=k and renders tile k/16 into the shared volume.
# Kubernetes expands $(VAR) in args from the container's environment. A
# failed pod is retried (backoffLimitPerIndex) and renders the same bits,
# since a tile's pixels do not depend on who rendered the others.
# Apply with deploy/kubernetes/run.sh, which waits and then merges.
apiVersion: batch/v1
kind: Job
metadata:
  name: vkwave-render
  labels:
    app: vkwave
spec:
  completionMode: Indexed
  completions: 16
  parallelism: 16
  backoffLimitPerIndex: 2
  template:
    metadata:
      labels:
        app: vkwave
    spec:
      restartPolicy: Never
      containers:
        - name: render
          image: vkwave:latest
          args:
            - render
            - cornell
            - --integrator
            - path
            - --width
            - "3840"
            - --height
            - "2160"
            - --spp
            - "1024"
            - --seed
            - "1"
            - --tile
            - $(JOB_COMPLETION_INDEX)/16
            - -o
            - /out/tile-$(JOB_COMPLETION_INDEX).exr
          resources:
            requests:
              cpu: "2"
              memory: 2Gi
          volumeMounts:
            - name: out
              mountPath: /out
      volumes:
        - name: out
          persistentVolumeClaim:
            claimName: vkwave-output
