apiVersion: v1
kind: PersistentVolumeClaim
metadata:
  name: prot2prot-structures
spec:
  accessModes: ["ReadWriteMany"]
  resources:
    requests:
      storage: 20Gi
