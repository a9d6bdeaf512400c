# One motiondbd pod. One replica only: SQLite has one writer, and the volume is ReadWriteOnce;
# strategy Recreate so the old pod has closed the database before the new one opens it.
# Probes use Kubernetes' built-in gRPC health probe (grpc.health.v1.Health, Kubernetes >= 1.24).
apiVersion: apps/v1
kind: Deployment
metadata:
  name: motiondb
  labels:
    app.kubernetes.io/name: motiondb
spec:
  replicas: 1
  strategy:
    type: Recreate
  selector:
    matchLabels:
      app.kubernetes.io/name: motiondb
  template:
    metadata:
      labels:
        app.kubernetes.io/name: motiondb
    spec:
      securityContext:
        runAsNonRoot: true
        runAsUser: 10001
        runAsGroup: 10001
        fsGroup: 10001
        seccompProfile:
          type: RuntimeDefault
      # SIGTERM: health turns NOT_SERVING, calls get shutdown_grace_seconds (10) to finish.
      terminationGracePeriodSeconds: 20
      containers:
        - name: motiondbd
          image: motiondb:latest
          imagePullPolicy: IfNotPresent
          args: ["--config", "/etc/motiondb/motiondbd.json"]
          ports:
            - name: grpc
              containerPort: 50051
            - name: metrics
              containerPort: 9464
          readinessProbe:
            grpc:
              port: 50051
              service: motiondb.v1.MotionDb
            periodSeconds: 5
            failureThreshold: 2
          livenessProbe:
            grpc:
              port: 50051
            initialDelaySeconds: 10
            periodSeconds: 15
            failureThreshold: 4
          startupProbe:
            grpc:
              port: 50051
            periodSeconds: 2
            failureThreshold: 60
          resources:
            requests:
              cpu: 500m
              memory: 512Mi
            limits:
              memory: 4Gi
          securityContext:
            allowPrivilegeEscalation: false
            readOnlyRootFilesystem: true
            capabilities:
              drop: ["ALL"]
          volumeMounts:
            - name: data
              mountPath: /var/lib/motiondb
            - name: config
              mountPath: /etc/motiondb
              readOnly: true
            - name: tmp
              mountPath: /tmp
      volumes:
        - name: data
          persistentVolumeClaim:
            claimName: motiondb-data
        - name: config
          configMap:
            name: motiondbd-config
        - name: tmp
          emptyDir: {}
