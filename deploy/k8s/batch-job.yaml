# A parameter sweep as an Indexed Job: pod I of 4 answers shard I of the
# sweep (`gaitplan batch --shard I --shards 4`) and writes
# results-I.ndjson to a shared volume; the shards put end to end in index
# order are the results of one run over the whole sweep (deploy/README.md).
#
#   kubectl create configmap gaitplan-sweep --from-file=sweep.ndjson   # or use the example below
#   kubectl apply -f deploy/k8s/batch-job.yaml
#   kubectl wait --for=condition=complete job/gaitplan-sweep --timeout=1h
#
# Not part of kustomization.yaml.
apiVersion: v1
kind: ConfigMap
metadata:
  name: gaitplan-sweep
  labels:
    app.kubernetes.io/name: gaitplan-sweep
data:
  sweep.ndjson: |
    {"hip": {"x_sd": 0.10, "x_ed": 0.30}}
    {"hip": {"x_sd": 0.11, "x_ed": 0.31}}
    {"hip": {"x_sd": 0.12, "x_ed": 0.33}}
    {"hip": {"x_sd": 0.13, "x_ed": 0.34}}
    {"preset": "paper-fig8", "hip": {"x_sd": 0.2, "x_ed": 0.3}}
    {"preset": "paper-fig8", "hip": {"x_sd": 0.21, "x_ed": 0.31}}
    {"preset": "paper-fig7", "hip": {"x_sd": 0.12, "x_ed": 0.33}}
    {"gait": {"step_period": 1.0}, "hip": {"x_sd": 0.12, "x_ed": 0.33}}
---
# Where the pods write their shards. ReadWriteMany: every pod mounts it at
# once (use a storage class that offers it, e.g. NFS or CephFS).
apiVersion: v1
kind: PersistentVolumeClaim
metadata:
  name: gaitplan-results
  labels:
    app.kubernetes.io/name: gaitplan-sweep
spec:
  accessModes: ["ReadWriteMany"]
  resources:
    requests:
      storage: 1Gi
---
apiVersion: batch/v1
kind: Job
metadata:
  name: gaitplan-sweep
  labels:
    app.kubernetes.io/name: gaitplan-sweep
spec:
  completionMode: Indexed
  completions: 4
  parallelism: 4
  backoffLimitPerIndex: 2
  maxFailedIndexes: 0
  ttlSecondsAfterFinished: 86400
  template:
    metadata:
      labels:
        app.kubernetes.io/name: gaitplan-sweep
    spec:
      restartPolicy: Never
      automountServiceAccountToken: false
      enableServiceLinks: false
      securityContext:
        runAsNonRoot: true
        runAsUser: 10001
        runAsGroup: 10001
        fsGroup: 10001
        seccompProfile:
          type: RuntimeDefault
      containers:
        - name: gaitplan
          image: gaitplan:0.1.0
          imagePullPolicy: IfNotPresent
          # The image has no shell: Kubernetes expands $(VAR) from env.
          # JOB_COMPLETION_INDEX is set by the Job controller in every pod.
          args:
            - batch
            - --op=evaluate
            - --input=/sweep/sweep.ndjson
            - --output=/results/results-$(JOB_COMPLETION_INDEX).ndjson
            - --shard=$(JOB_COMPLETION_INDEX)
          env:
            # Must equal spec.completions.
            - name: GAITPLAN_SHARDS
              value: "4"
          resources:
            requests:
              cpu: "1"
              memory: 256Mi
            limits:
              cpu: "2"
              memory: 1Gi
          securityContext:
            allowPrivilegeEscalation: false
            readOnlyRootFilesystem: true
            privileged: false
            runAsNonRoot: true
            capabilities:
              drop: ["ALL"]
          volumeMounts:
            - name: sweep
              mountPath: /sweep
              readOnly: true
            - name: results
              mountPath: /results
      volumes:
        - name: sweep
          configMap:
            name: gaitplan-sweep
        - name: results
          persistentVolumeClaim:
            claimName: gaitplan-results
