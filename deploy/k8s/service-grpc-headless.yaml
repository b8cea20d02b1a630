# Headless: DNS answers every ready pod's address, so a gRPC client that
# resolves dns:///gaitplan-grpc-headless:50051 with the round_robin policy
# spreads its calls over all pods (deploy/README.md).
apiVersion: v1
kind: Service
metadata:
  name: gaitplan-grpc-headless
  labels:
    app.kubernetes.io/name: gaitplan
spec:
  clusterIP: None
  selector:
    app.kubernetes.io/name: gaitplan
  ports:
    - name: grpc
      port: 50051
      targetPort: grpc
      protocol: TCP
      appProtocol: kubernetes.io/h2c
