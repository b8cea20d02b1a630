# The ClusterIP Service: HTTP (JSON, protobuf, NDJSON, probes, metrics) and
# gRPC. kube-proxy balances connections, not requests: see deploy/README.md
# on gRPC load balancing (gaitplan-grpc-headless).
apiVersion: v1
kind: Service
metadata:
  name: gaitplan
  labels:
    app.kubernetes.io/name: gaitplan
spec:
  type: ClusterIP
  selector:
    app.kubernetes.io/name: gaitplan
  ports:
    - name: http
      port: 8080
      targetPort: http
      protocol: TCP
      appProtocol: http
    - name: grpc
      port: 50051
      targetPort: grpc
      protocol: TCP
      appProtocol: kubernetes.io/h2c
