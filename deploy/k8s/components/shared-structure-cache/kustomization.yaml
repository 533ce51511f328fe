# One structure cache for every pod: a ReadWriteMany volume, so an ID is
# downloaded once for the whole fleet and survives pod restarts. Needs an RWX
# storage class (NFS, CephFS, ...); the fetcher's writes (temporary file +
# rename in the cache folder) are safe with several writers. README: Kubernetes.
apiVersion: kustomize.config.k8s.io/v1alpha1
kind: Component
resources:
  - pvc.yaml
patches:
  - patch: |-
      apiVersion: apps/v1
      kind: Deployment
      metadata:
        name: prot2prot
      spec:
        template:
          spec:
            volumes:
              - name: structures
                emptyDir: null
                persistentVolumeClaim:
                  claimName: prot2prot-structures
