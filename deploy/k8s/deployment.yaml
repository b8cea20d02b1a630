apiVersion: apps/v1
kind: Deployment
metadata:
  name: gaitplan
  labels:
    app.kubernetes.io/name: gaitplan
spec:
  replicas: 2
  revisionHistoryLimit: 5
  selector:
    matchLabels:
      app.kubernetes.io/name: gaitplan
  strategy:
    type: RollingUpdate
    rollingUpdate:
      maxSurge: 1
      maxUnavailable: 0
  template:
    metadata:
      labels:
        app.kubernetes.io/name: gaitplan
    spec:
      # Longer than GAITPLAN_SHUTDOWN_DELAY + GAITPLAN_DRAIN_TIMEOUT (5 s + 20 s):
      # the kubelet's SIGKILL must not cut the drain short.
      terminationGracePeriodSeconds: 35
      automountServiceAccountToken: false
      enableServiceLinks: false
      securityContext:
        runAsNonRoot: true
        runAsUser: 10001
        runAsGroup: 10001
        seccompProfile:
          type: RuntimeDefault
      containers:
        - name: gaitplan
          image: gaitplan:0.1.0
          imagePullPolicy: IfNotPresent
          args: ["serve"]
          ports:
            - name: http
              containerPort: 8080
              protocol: TCP
            - name: grpc
              containerPort: 50051
              protocol: TCP
          env:
            - name: GAITPLAN_HTTP
              value: "0.0.0.0:8080"
            - name: GAITPLAN_GRPC
              value: "0.0.0.0:50051"
            # As many planner calls at once as the CPU limit allows; one more
            # is answered 429 / RESOURCE_EXHAUSTED at once (clients retry
            # another pod) instead of queueing.
            - name: GAITPLAN_CONCURRENCY
              value: "2"
            - name: GAITPLAN_REQUEST_DEADLINE
              value: "30s"
            - name: GAITPLAN_BODY_LIMIT
              value: "1048576"
            # After SIGTERM: answer 503 on /readyz for 5 s so that endpoints
            # drop the pod, then let in-flight calls finish for up to 20 s.
            - name: GAITPLAN_SHUTDOWN_DELAY
              value: "5s"
            - name: GAITPLAN_DRAIN_TIMEOUT
              value: "20s"
            - name: GAITPLAN_JSON_LOGS
              value: "true"
            - name: GAITPLAN_LOG
              value: "info"
          readinessProbe:
            httpGet:
              path: /readyz
              port: http
            periodSeconds: 5
            timeoutSeconds: 2
            failureThreshold: 1
          livenessProbe:
            httpGet:
              path: /healthz
              port: http
            initialDelaySeconds: 5
            periodSeconds: 10
            timeoutSeconds: 3
            failureThreshold: 3
          startupProbe:
            httpGet:
              path: /healthz
              port: http
            periodSeconds: 1
            failureThreshold: 30
          resources:
            requests:
              cpu: "1"
              memory: 128Mi
            limits:
              cpu: "2"
              memory: 512Mi
          securityContext:
            allowPrivilegeEscalation: false
            readOnlyRootFilesystem: true
            privileged: false
            runAsNonRoot: true
            capabilities:
              drop: ["ALL"]
