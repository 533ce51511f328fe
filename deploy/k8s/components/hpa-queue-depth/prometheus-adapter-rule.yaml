# For prometheus-adapter's configuration (its `rules:` list; not a resource
# of this kustomization): exposes the gauge per pod as
# prot2prot_render_queue_depth, which hpa-queue-depth's HPA averages.
rules:
  - seriesQuery: 'prot2prot_render_queue_depth{namespace!="",pod!=""}'
    resources:
      overrides:
        namespace: {resource: namespace}
        pod: {resource: pod}
    name:
      matches: "^prot2prot_render_queue_depth$"
      as: "prot2prot_render_queue_depth"
    metricsQuery: 'max_over_time(<<.Series>>{<<.LabelMatchers>>}[1m])'
