# The SQLite database (and its -wal / -shm files) on one ReadWriteOnce volume. SQLite wants a
# local POSIX file system: use a block-backed storage class, not NFS.
apiVersion: v1
kind: PersistentVolumeClaim
metadata:
  name: motiondb-data
  labels:
    app.kubernetes.io/name: motiondb
spec:
  accessModes: ["ReadWriteOnce"]
  resources:
    requests:
      storage: 20Gi
