# A rehabsim sweep as a Kubernetes Indexed Job: each completion index runs one shard.
# Set completions (the shard count) and --shard-count to the same N, the image to one that
# holds the rehabsim binary and the scenarios, and the volume to storage every pod shares.
# When the job has completed:  rehabsim sweep-merge /results/sweep --out /results/sweep_all
apiVersion: batch/v1
kind: Job
metadata:
  name: rehabsim-sweep
spec:
  completionMode: Indexed
  completions: 16
  parallelism: 8
  backoffLimitPerIndex: 2
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: shard
          image: REPLACE-WITH-YOUR-REHABSIM-IMAGE
          command: ["rehabsim"]
          args:
            - sweep
            - scenarios/sweep_cable_leg_gains.toml
            - --out
            - /results/sweep
            - --shard
            - env
            - --shard-count
            - "16"
            - --jobs
            - "2"
          resources:
            requests:
              cpu: "2"
          volumeMounts:
            - name: results
              mountPath: /results
      volumes:
        - name: results
          persistentVolumeClaim:
            claimName: REPLACE-WITH-A-SHARED-CLAIM
