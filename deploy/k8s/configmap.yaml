# motiondbd's config file, mounted at /etc/motiondb/motiondbd.json (see deployment.yaml).
# The same settings as deploy/config/motiondbd.container.json, the image's own file (checked by
# tests/deploy/deploy_test.py); every key is explained in motiondbd.example.json.
apiVersion: v1
kind: ConfigMap
metadata:
  name: motiondbd-config
  labels:
    app.kubernetes.io/name: motiondb
data:
  motiondbd.json: |
    {
      // All interfaces inside the pod; the Service is the only way in.
      "listen": "0.0.0.0:50051",
      "db": "/var/lib/motiondb/motiondb.sqlite",
      "log_format": "json",
      "log_level": "info",
      // Plain gRPC inside the cluster: put TLS in front (ingress or mesh), or mount a
      // certificate and set tls_cert / tls_key and drop "insecure".
      "insecure": true,
      "metrics_listen": "0.0.0.0:9464",
      // Large uploads that do not spool into the library's .sources folder, and long clips'
      // feature tracks: the pod's root filesystem is read-only, its /tmp an emptyDir on disk.
      "upload_spool_dir": "/tmp"
    }
