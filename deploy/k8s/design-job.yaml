# A design too big for one machine as an Indexed Job: pod I of 4 evaluates
# shard I of the candidate foot motions (`gaitplan design --shard I
# --shards 4`) and writes design-I.json to the shared volume of
# batch-job.yaml (the PersistentVolumeClaim gaitplan-results); merging the
# four answers gives the answer of one run (deploy/README.md):
#
#   kubectl create configmap gaitplan-design --from-file=design.json   # or use the example below
#   kubectl apply -f deploy/k8s/design-job.yaml
#   kubectl wait --for=condition=complete job/gaitplan-design --timeout=1h
#   gaitplan design --merge design-0.json design-1.json design-2.json design-3.json
#
# Not part of kustomization.yaml.
apiVersion: v1
kind: ConfigMap
metadata:
  name: gaitplan-design
  labels:
    app.kubernetes.io/name: gaitplan-design
data:
  design.json: |
    {"ranges": {"toe_off_angle": [-0.4, 0.0, 0.1], "heel_strike_angle": [0.0, 0.2, 0.1],
                "apex_lift": [0.02, 0.16, 0.035]},
     "limits": {"knee": {"torque": 120.0}},
     "hip_search": {"resolution": 0.025}}
---
apiVersion: batch/v1
kind: Job
metadata:
  name: gaitplan-design
  labels:
    app.kubernetes.io/name: gaitplan-design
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
        app.kubernetes.io/name: gaitplan-design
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
            - design
            - --input=/design/design.json
            - --output=/results/design-$(JOB_COMPLETION_INDEX).json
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
            - name: design
              mountPath: /design
              readOnly: true
            - name: results
              mountPath: /results
      volumes:
        - name: design
          configMap:
            name: gaitplan-design
        - name: results
          persistentVolumeClaim:
            claimName: gaitplan-results
