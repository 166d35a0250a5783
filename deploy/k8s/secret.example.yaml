# The admin token (enrolment and deletion), mounted as a file into every
# omote-server pod; never an argument. Create it with a random value:
#   kubectl create namespace omote
#   kubectl -n omote create secret generic omote-admin \
#     --from-literal=admin-token="$(openssl rand -hex 16)"
# or fill in and apply this file (and then delete your copy).
apiVersion: v1
kind: Secret
metadata:
  name: omote-admin
  namespace: omote
type: Opaque
stringData:
  admin-token: REPLACE-WITH-THE-OUTPUT-OF-openssl-rand-hex-16
