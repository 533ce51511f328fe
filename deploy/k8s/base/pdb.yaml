# Voluntary disruptions (node drains, upgrades) keep one replica serving.
apiVersion: policy/v1
kind: PodDisruptionBudget
metadata:
  name: prot2prot
spec:
  minAvailable: 1
  # kustomize's labels add the rest of the selector; without one the budget
  # would cover no pod.
  selector:
    matchLabels:
      app.kubernetes.io/name: prot2prot
  unhealthyPodEvictionPolicy: AlwaysAllow
