apiVersion: batch/v1
kind: Job
metadata:
  name: prot2prot-batch
spec:
  completionMode: Indexed
  # Shards; PROT2PROT_SHARD_COUNT below must be the same number.
  completions: 4
  parallelism: 4
  # A shard that exits 1 (some of its jobs failed) is tried again: done
  # images are skipped, so only the failures (a mirror hiccup, say) rerun.
  backoffLimitPerIndex: 2
  podFailurePolicy:
    rules:
      # 2 usage, 3 unusable manifest or flags, 4 models missing: trying
      # again gives the same answer.
      - action: FailIndex
        onExitCodes:
          containerName: batch
          operator: In
          values: [2, 3, 4]
      - action: Ignore
        onPodConditions:
          - type: DisruptionTarget
            status: "True"
  ttlSecondsAfterFinished: 86400
  template:
    spec:
      restartPolicy: Never
      automountServiceAccountToken: false
      securityContext:
        runAsNonRoot: true
        runAsUser: 10001
        runAsGroup: 10001
        fsGroup: 10001
        seccompProfile:
          type: RuntimeDefault
      containers:
        - name: batch
          image: prot2prot
          args:
            - batch
            - /etc/prot2prot/jobs/jobs.jsonl
            - --out
            - /out
            - --style
            - chalk
            - --size
            - "512"
          env:
            - name: PROT2PROT_SHARD_COUNT
              value: "4"
          envFrom:
            - configMapRef:
                name: prot2prot-batch-config
          resources:
            requests:
              cpu: "2"
              memory: 1Gi
            limits:
              cpu: "2"
              memory: 1Gi
          securityContext:
            allowPrivilegeEscalation: false
            readOnlyRootFilesystem: true
            capabilities:
              drop: ["ALL"]
          volumeMounts:
            - name: jobs
              mountPath: /etc/prot2prot/jobs
              readOnly: true
            - name: out
              mountPath: /out
            - name: tmp
              mountPath: /tmp
            - name: structures
              mountPath: /var/lib/prot2prot/structures
      volumes:
        - name: jobs
          configMap:
            name: prot2prot-batch-jobs
        - name: out
          persistentVolumeClaim:
            claimName: prot2prot-batch-output
        - name: tmp
          emptyDir:
            sizeLimit: 256Mi
        - name: structures
          emptyDir:
            sizeLimit: 4Gi
