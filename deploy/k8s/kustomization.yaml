# kubectl apply -k deploy/k8s
# The batch Job (batch-job.yaml) is not part of this: kubectl apply -f it.
apiVersion: kustomize.config.k8s.io/v1beta1
kind: Kustomization
labels:
  - pairs:
      app.kubernetes.io/part-of: gaitplan
resources:
  - deployment.yaml
  - service.yaml
  - service-grpc-headless.yaml
  - hpa.yaml
  - pdb.yaml
images:
  - name: gaitplan
    newTag: 0.1.0
