# The render service: Deployment, Service, HPA (CPU), PDB and the PROT2PROT_*
# ConfigMap. Per-pod structure cache (emptyDir); a shared one is the
# component ../components/shared-structure-cache. README: Kubernetes.
apiVersion: kustomize.config.k8s.io/v1beta1
kind: Kustomization
labels:
  - pairs:
      app.kubernetes.io/name: prot2prot
      app.kubernetes.io/component: render
    includeSelectors: true
resources:
  - deployment.yaml
  - service.yaml
  - hpa.yaml
  - pdb.yaml
configMapGenerator:
  - name: prot2prot-config
    envs:
      - config.env
images:
  - name: prot2prot
    newName: localhost/prot2prot
    newTag: dev
