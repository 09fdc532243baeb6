# The shared volume the tiles and the merged frame go to (ReadWriteMany:
# every render pod writes its tile, the merge pod reads them all).
apiVersion: v1
kind: PersistentVolumeClaim
metadata:
  name: vkwave-output
spec:
  accessModes: ["ReadWriteMany"]
  resources:
    requests:
      storage: 10Gi
