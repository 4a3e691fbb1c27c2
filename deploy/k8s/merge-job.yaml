# Apply once the campaign Job is complete: joins the shards' reports.
apiVersion: batch/v1
kind: Job
metadata:
  name: swarmcheck-merge
  labels: {app: swarmcheck-merge}
spec:
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: merge
          image: swarmcheck:latest
          command: ["/bin/sh", "-c"]
          args:
            - swarmcheck merge /out/report-*.json -o /out/merged.json --junit /out/junit.xml
          volumeMounts:
            - {name: out, mountPath: /out}
      volumes:
        - name: out
          persistentVolumeClaim: {claimName: swarmcheck-campaign}
