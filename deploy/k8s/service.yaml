# gRPC on 50051 and Prometheus metrics on 9464 inside the cluster.
apiVersion: v1
kind: Service
metadata:
  name: motiondb
  labels:
    app.kubernetes.io/name: motiondb
  annotations:
    prometheus.io/scrape: "true"
    prometheus.io/port: "9464"
    prometheus.io/path: /metrics
spec:
  type: ClusterIP
  selector:
    app.kubernetes.io/name: motiondb
  ports:
    - name: grpc
      port: 50051
      targetPort: grpc
      appProtocol: grpc
    - name: metrics
      port: 9464
      targetPort: metrics
