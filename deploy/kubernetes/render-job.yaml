# The tiles as an Indexed Job (made by deploy/kubernetes/run.sh): pod k
# renders tile k % 16 (of frame first + k / 16 for an animation)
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
          command: ["sh", "-c"]
          args:
            - |
              k=$JOB_COMPLETION_INDEX
              t=`expr $k % $VKWAVE_TILES`
              out=/out
              if [ -n "$VKWAVE_FIRST_FRAME" ]; then
                f=`expr $VKWAVE_FIRST_FRAME + $k / $VKWAVE_TILES`
                out=/out/`printf frame-%04d $f`
                set -- "$@" --frame $f
              fi
              mkdir -p $out
              exec vkwave render "$@" --tile $t/$VKWAVE_TILES -o $out/tile-$t.exr
            - vkwave-task
            - "cornell"
            - "--integrator"
            - "path"
            - "--width"
            - "3840"
            - "--height"
            - "2160"
            - "--spp"
            - "1024"
            - "--seed"
            - "1"
          env:
            - name: VKWAVE_TILES
              value: "16"
            - name: VKWAVE_FIRST_FRAME
              value: ""
          resources:
            requests:
              cpu: "2"
              memory: "2Gi"
          volumeMounts:
            - name: out
              mountPath: /out
      volumes:
        - name: out
          persistentVolumeClaim:
            claimName: vkwave-output
