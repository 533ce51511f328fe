# Batch rendering as a Kubernetes Indexed Job: `prot2prot batch` in each pod
# takes its shard from JOB_COMPLETION_INDEX (set by Kubernetes) and
# PROT2PROT_SHARD_COUNT (= completions), renders it into the shared output
# volume, and skips what a previous try finished. Edit jobs.jsonl (the
# manifest, README: Batch rendering) and apply: `kubectl apply -k deploy/k8s/batch`.
# A Job's pod template cannot change once created: delete the Job (not the
# volume) before applying a new list; finished images are skipped.
apiVersion: kustomize.config.k8s.io/v1beta1
kind: Kustomization
labels:
  - pairs:
      app.kubernetes.io/name: prot2prot
      app.kubernetes.io/component: batch
resources:
  - job.yaml
  - pvc.yaml
configMapGenerator:
  - name: prot2prot-batch-jobs
    files:
      - jobs.jsonl
  - name: prot2prot-batch-config
    envs:
      - config.env
images:
  - name: prot2prot
    newName: localhost/prot2prot
    newTag: dev
