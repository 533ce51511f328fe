apiVersion: apps/v1
kind: Deployment
metadata:
  name: prot2prot
spec:
  # No replicas: the HorizontalPodAutoscaler owns the count (hpa.yaml).
  revisionHistoryLimit: 5
  strategy:
    type: RollingUpdate
    rollingUpdate:
      maxUnavailable: 0
      maxSurge: 1
  template:
    metadata:
      annotations:
        prometheus.io/scrape: "true"
        prometheus.io/port: "8080"
        prometheus.io/path: /metrics
    spec:
      automountServiceAccountToken: false
      # Longer than a request may take (PROT2PROT_DEADLINE_MS, 30 s) plus
      # the preStop pause: SIGTERM lets in-flight renders finish, then exit 0.
      terminationGracePeriodSeconds: 45
      securityContext:
        runAsNonRoot: true
        runAsUser: 10001
        runAsGroup: 10001
        fsGroup: 10001
        seccompProfile:
          type: RuntimeDefault
      topologySpreadConstraints:
        - maxSkew: 1
          topologyKey: kubernetes.io/hostname
          whenUnsatisfiable: ScheduleAnyway
          labelSelector:
            matchLabels:
              app.kubernetes.io/name: prot2prot
      containers:
        - name: prot2prot
          image: prot2prot
          args: ["serve"]
          ports:
            - name: http
              containerPort: 8080
          envFrom:
            - configMapRef:
                name: prot2prot-config
          # Measured (README: Kubernetes): the models' sessions take 1.75 GiB
          # once warm, 2.16 GiB at the peak of a load that filled both caches
          # (PROT2PROT_CACHE_BYTES + PROT2PROT_STRUCTURE_CACHE_BYTES, 256 MiB
          # in config.env; more cache needs as much more memory); a render
          # uses every core it is given.
          resources:
            requests:
              cpu: "2"
              memory: 2560Mi
            limits:
              cpu: "2"
              memory: 3072Mi
          # Model load, reference checks and warm-up of every served size
          # happen before the port opens; up to 3 minutes on a slow node.
          startupProbe:
            httpGet:
              path: /readyz
              port: http
            periodSeconds: 5
            failureThreshold: 36
          readinessProbe:
            httpGet:
              path: /readyz
              port: http
            periodSeconds: 5
            failureThreshold: 2
          livenessProbe:
            httpGet:
              path: /healthz
              port: http
            periodSeconds: 10
            timeoutSeconds: 3
            failureThreshold: 3
          lifecycle:
            # Endpoints drop the pod before it stops listening.
            preStop:
              exec:
                command: ["sleep", "5"]
          securityContext:
            allowPrivilegeEscalation: false
            readOnlyRootFilesystem: true
            capabilities:
              drop: ["ALL"]
          # The only writable paths: /tmp (MP4 encoding) and the structure
          # cache.
          volumeMounts:
            - name: tmp
              mountPath: /tmp
            - name: structures
              mountPath: /var/lib/prot2prot/structures
      volumes:
        - name: tmp
          emptyDir:
            sizeLimit: 1Gi
        # Per pod: each pod downloads an ID once and keeps it until it goes.
        - name: structures
          emptyDir:
            sizeLimit: 4Gi
