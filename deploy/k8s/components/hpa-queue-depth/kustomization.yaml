# Scale on the render queue instead of CPU: prot2prot_render_queue_depth
# (renders waiting for a worker) from /metrics, averaged over the pods. Needs
# Prometheus scraping the pods (the Deployment's prometheus.io annotations)
# and prometheus-adapter serving the metric to the custom metrics API with
# the rule in prometheus-adapter-rule.yaml. README: Kubernetes.
apiVersion: kustomize.config.k8s.io/v1alpha1
kind: Component
patches:
  - target:
      kind: HorizontalPodAutoscaler
      name: prot2prot
    patch: |-
      - op: replace
        path: /spec/metrics
        value:
          - type: Pods
            pods:
              metric:
                name: prot2prot_render_queue_depth
              target:
                type: AverageValue
                averageValue: "2"
