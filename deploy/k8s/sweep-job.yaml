# A sweep as a Kubernetes Indexed Job: each pod runs the slice its JOB_COMPLETION_INDEX names
# (of `--shards`, which must equal `completions`) into a shared volume; every pod rewrites the
# summary from the reports there, so once the last completes `summary.md` covers the sweep.
# A failed pod is retried and skips the trials it had finished.
#
#   kubectl apply -f deploy/k8s/sweep-job.yaml
apiVersion: batch/v1
kind: Job
metadata:
  name: mason-sweep
spec:
  completionMode: Indexed
  completions: 8
  parallelism: 8
  backoffLimit: 16
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: sweep
          # An image with the release binary at /usr/local/bin/mason (cargo build --release -p mason).
          image: mason:latest
          command:
            - mason
            - sweep
            - --seeds
            - "1..256"
            - --set
            - planner.ugv_trip_load=2,3,4
            - --shards
            - "8"
            - --jobs
            - "4"
            - --out
            - /sweeps/trip-load
          resources:
            requests:
              cpu: "4"
          volumeMounts:
            - name: sweeps
              mountPath: /sweeps
      volumes:
        - name: sweeps
          persistentVolumeClaim:
            claimName: mason-sweeps
