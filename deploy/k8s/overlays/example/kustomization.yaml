# An example lab deployment: its own namespace, the image from the lab's
# registry, a shared structure cache, more replicas at most, and a larger
# PNG cache. Copy this folder and edit it: `kubectl apply -k deploy/k8s/overlays/example`.
apiVersion: kustomize.config.k8s.io/v1beta1
kind: Kustomization
namespace: prot2prot
resources:
  - namespace.yaml
  - ../../base
components:
  - ../../components/shared-structure-cache
images:
  - name: localhost/prot2prot
    newName: registry.example.org/lab/prot2prot
    newTag: 0.1.0
configMapGenerator:
  - name: prot2prot-config
    behavior: merge
    literals:
      - PROT2PROT_CACHE_BYTES=268435456
patches:
  - target:
      kind: HorizontalPodAutoscaler
      name: prot2prot
    patch: |-
      - op: replace
        path: /spec/maxReplicas
        value: 20
  # The larger PNG cache needs the memory (128 MiB more than the base).
  - target:
      kind: Deployment
      name: prot2prot
    patch: |-
      - op: replace
        path: /spec/template/spec/containers/0/resources/limits/memory
        value: 3200Mi
      - op: replace
        path: /spec/template/spec/containers/0/resources/requests/memory
        value: 2688Mi
