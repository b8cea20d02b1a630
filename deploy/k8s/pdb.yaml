apiVersion: policy/v1
kind: PodDisruptionBudget
metadata:
  name: gaitplan
  labels:
    app.kubernetes.io/name: gaitplan
spec:
  minAvailable: 1
  selector:
    matchLabels:
      app.kubernetes.io/name: gaitplan
