apiVersion: v1
kind: Namespace
metadata:
  name: prot2prot
  labels:
    pod-security.kubernetes.io/enforce: restricted
