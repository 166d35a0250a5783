# omote on Kubernetes: `kubectl apply -k deploy/k8s` after creating the
# namespace and the admin token Secret (see secret.example.yaml; it is not
# listed here on purpose, so that no placeholder token is ever deployed).
apiVersion: kustomize.config.k8s.io/v1beta1
kind: Kustomization
namespace: omote
resources:
  - store-pvc.yaml
  - omote-server.yaml
  - haproxy.yaml
