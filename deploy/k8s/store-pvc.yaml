# The avatar store, shared by every omote-server pod: an instance that takes
# over another's avatars reads them from here. It must be ReadWriteMany and
# give the POSIX guarantees the store relies on: fsync, atomic rename within
# a directory, and renameat2(RENAME_EXCHANGE) for re-enrolment (NFS lacks
# RENAME_EXCHANGE: there a re-enrolment fails with STORE_FAILED and leaves
# the old profile; enrolment, deletion and serving work). CephFS or a
# cluster filesystem is the usual choice; set storageClassName to yours.
apiVersion: v1
kind: PersistentVolumeClaim
metadata:
  name: omote-store
  labels:
    app.kubernetes.io/name: omote
spec:
  accessModes: ["ReadWriteMany"]
  # storageClassName: cephfs
  resources:
    requests:
      # A profile is the scan (512 x 450: about 2.3 MB of EXR), landmarks
      # and meta: 10 GiB hold a few thousand avatars.
      storage: 10Gi
