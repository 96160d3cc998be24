# perceptd on Kubernetes: three replicas sharing one ReadWriteMany model
# store, native gRPC probes on grpc.health.v1, Prometheus scrape
# annotations, and a HorizontalPodAutoscaler on CPU.
#   kubectl apply -f deploy/k8s/
# Clients that balance per call (the CLI and the Python client with
# clients/service_config.json: round robin) use the headless Service
# dns:///perceptd-headless:50051; "perceptd" is a ClusterIP Service, whose
# connections stay on one pod (what a training session needs: its job lives
# on the replica that runs it).
apiVersion: v1
kind: PersistentVolumeClaim
metadata:
  name: percept-models
spec:
  accessModes: [ReadWriteMany]
  resources:
    requests:
      storage: 20Gi
---
apiVersion: apps/v1
kind: Deployment
metadata:
  name: perceptd
  labels: {app: perceptd}
spec:
  replicas: 3
  selector:
    matchLabels: {app: perceptd}
  template:
    metadata:
      labels: {app: perceptd}
      annotations:
        prometheus.io/scrape: "true"
        prometheus.io/port: "9090"
        prometheus.io/path: /metrics
    spec:
      terminationGracePeriodSeconds: 30
      securityContext:
        runAsNonRoot: true
        runAsUser: 10001
        fsGroup: 10001
      containers:
        - name: perceptd
          image: percept:latest
          args:
            - --listen=0.0.0.0:50051
            - --metrics-listen=0.0.0.0:9090
            - --model-store=/var/lib/percept
            - --jobs-dir=/var/lib/percept-jobs
            - --data-root=/data
            - --store-poll-s=2
            - --shutdown-grace-s=20
          ports:
            - {name: grpc, containerPort: 50051}
            - {name: metrics, containerPort: 9090}
          livenessProbe:
            grpc: {port: 50051}
            initialDelaySeconds: 5
            periodSeconds: 10
            failureThreshold: 3
          readinessProbe:
            grpc: {port: 50051, service: percept.v1.Perception}
            periodSeconds: 5
            failureThreshold: 2
          startupProbe:
            grpc: {port: 50051}
            periodSeconds: 2
            failureThreshold: 60
          resources:
            requests: {cpu: "1", memory: 2Gi}
            limits: {memory: 6Gi}
          volumeMounts:
            - {name: models, mountPath: /var/lib/percept}
            - {name: jobs, mountPath: /var/lib/percept-jobs}
            - {name: data, mountPath: /data, readOnly: true}
      volumes:
        - name: models
          persistentVolumeClaim: {claimName: percept-models}
        - name: jobs
          emptyDir: {}
        - name: data
          persistentVolumeClaim: {claimName: percept-data, readOnly: true}
---
apiVersion: v1
kind: Service
metadata:
  name: perceptd
spec:
  selector: {app: perceptd}
  ports:
    - {name: grpc, port: 50051, targetPort: grpc, appProtocol: kubernetes.io/h2c}
    - {name: metrics, port: 9090, targetPort: metrics}
---
apiVersion: v1
kind: Service
metadata:
  name: perceptd-headless
spec:
  clusterIP: None
  selector: {app: perceptd}
  ports:
    - {name: grpc, port: 50051, targetPort: grpc, appProtocol: kubernetes.io/h2c}
---
apiVersion: autoscaling/v2
kind: HorizontalPodAutoscaler
metadata:
  name: perceptd
spec:
  scaleTargetRef:
    apiVersion: apps/v1
    kind: Deployment
    name: perceptd
  minReplicas: 3
  maxReplicas: 10
  metrics:
    - type: Resource
      resource:
        name: cpu
        target: {type: Utilization, averageUtilization: 70}
