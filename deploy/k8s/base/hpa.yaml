# One render uses every core it is given (README: worker × thread split), so
# CPU follows load closely. The queue-depth variant is the component
# ../components/hpa-queue-depth.
apiVersion: autoscaling/v2
kind: HorizontalPodAutoscaler
metadata:
  name: prot2prot
spec:
  scaleTargetRef:
    apiVersion: apps/v1
    kind: Deployment
    name: prot2prot
  minReplicas: 2
  maxReplicas: 10
  metrics:
    - type: Resource
      resource:
        name: cpu
        target:
          type: Utilization
          averageUtilization: 70
  behavior:
    # A new pod takes its start-up (model load and warm-up) before it helps:
    # scale up promptly, down slowly.
    scaleUp:
      stabilizationWindowSeconds: 0
      policies:
        - type: Pods
          value: 2
          periodSeconds: 60
    scaleDown:
      stabilizationWindowSeconds: 300
      policies:
        - type: Pods
          value: 1
          periodSeconds: 60
