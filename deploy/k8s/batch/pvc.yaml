# Where every shard writes: ReadWriteMany, since the pods may run on
# different nodes at once (with ReadWriteOnce, set parallelism: 1).
apiVersion: v1
kind: PersistentVolumeClaim
metadata:
  name: prot2prot-batch-output
spec:
  accessModes: ["ReadWriteMany"]
  resources:
    requests:
      storage: 50Gi
