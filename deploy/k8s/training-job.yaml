# Centralized training as a Kubernetes Job: the percept CLI asks perceptd
# (through the ClusterIP Service, so the whole session stays on one replica)
# to train on files under its data root and waits for the job. The new
# version lands in the shared store; every replica serves it within
# --store-poll-s plus its load time.
apiVersion: batch/v1
kind: Job
metadata:
  name: percept-train-oakland
spec:
  backoffLimit: 2
  ttlSecondsAfterFinished: 86400
  template:
    spec:
      restartPolicy: Never
      securityContext:
        runAsNonRoot: true
        runAsUser: 10001
      containers:
        - name: train
          image: percept:latest
          command: ["/usr/local/bin/percept"]
          args:
            - --server=perceptd:50051
            - train
            - --kind=pointwise
            - --name=oakland-pointwise
            - --server-side
            - --data=/data/oakland/oakland_part3_am.xyz_label_conf
            - --data=/data/oakland/oakland_part3_an.xyz_label_conf
            - --label-map=/data/label_maps/oakland5.txt
            - --wait
