# A sharded swarmcheck campaign as a Kubernetes Indexed Job, then a merge Job.
#
#   docker build -t swarmcheck -f deploy/k8s/Dockerfile .   (any image with the binary and specs/)
#   kubectl apply -f deploy/k8s/campaign-job.yaml
#   kubectl wait --for=condition=complete job/swarmcheck-campaign --timeout=4h
#   kubectl apply -f deploy/k8s/merge-job.yaml
#
# Kubernetes sets JOB_COMPLETION_INDEX (0 .. completions-1) in every pod of an Indexed Job;
# it sets no count, so SWARMCHECK_SHARD_COUNT must equal .spec.completions.
apiVersion: v1
kind: PersistentVolumeClaim
metadata:
  name: swarmcheck-campaign
spec:
  accessModes: [ReadWriteMany]
  resources:
    requests:
      storage: 5Gi
---
apiVersion: batch/v1
kind: Job
metadata:
  name: swarmcheck-campaign
spec:
  completionMode: Indexed
  completions: 4
  parallelism: 4
  backoffLimitPerIndex: 1
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: shard
          image: swarmcheck:latest
          workingDir: /swarmcheck
          env:
            - name: SWARMCHECK_SHARD_COUNT
              value: "4" # = completions
          command: ["/bin/sh", "-c"]
          # Exit 1 means a run failed: a finding, kept in the report, not a pod failure.
          args:
            - >-
              swarmcheck check specs/pentagram.toml specs/ring.toml specs/corridor.toml
              --seeds 0..10000 --shard auto
              --corpus /out/corpus-$JOB_COMPLETION_INDEX
              --json-report /out/report-$JOB_COMPLETION_INDEX.json || [ $? -eq 1 ]
          resources:
            requests: {cpu: "4", memory: 4Gi}
          volumeMounts:
            - {name: out, mountPath: /out}
      volumes:
        - name: out
          persistentVolumeClaim: {claimName: swarmcheck-campaign}
