# Reprocessing of an archive, one UTC day per index (Indexed Job): pod i calibrates day
# START_DATE + i with `staff calibrate` through /usr/local/bin/staff-reprocess-day
# (deploy/kubernetes/reprocess-day.sh in the image). The overlap between days and how each sample
# is written exactly once are explained at the top of that script and in docs/deployment.md.
# Edit START_DATE, completions (the number of days), SPACECRAFT and FRAME, then
#   kubectl apply -k deploy/kubernetes   (or kubectl create -f on the rendered Job for a new run)
apiVersion: batch/v1
kind: Job
metadata:
  name: staff-reprocess-2001-08
  labels: {app.kubernetes.io/name: staff-reprocess, app.kubernetes.io/part-of: staff-sc}
spec:
  completionMode: Indexed
  completions: 31          # days: 2001-08-01 .. 2001-08-31
  parallelism: 2
  backoffLimit: 6
  ttlSecondsAfterFinished: 604800
  template:
    metadata:
      labels: {app.kubernetes.io/name: staff-reprocess, app.kubernetes.io/part-of: staff-sc}
    spec:
      restartPolicy: Never
      securityContext:
        runAsNonRoot: true
        runAsUser: 10001
        runAsGroup: 10001
        fsGroup: 10001
        seccompProfile: {type: RuntimeDefault}
      containers:
        - name: reprocess
          image: staff-sc/staffd:0.1.0
          imagePullPolicy: IfNotPresent
          command: ["/usr/local/bin/staff-reprocess-day"]
          env:
            - {name: START_DATE, value: "2001-08-01"}
            - {name: SPACECRAFT, value: "1"}
            - {name: FRAME, value: "sr2"}
            - {name: FORMAT, value: "nc"}     # netCDF-4 (docs/products.md); cdf or csv
            - {name: SPECTRA, value: "1"}
            - {name: CONFIG, value: /etc/staff/conf.d/staffd.textproto}
            - {name: ARCHIVE_DIR, value: /archive/raw}
            - {name: OUT_DIR, value: /archive/calibrated}
            - {name: OVERLAP_BYTES, value: "262144"}
            - {name: TMPDIR, value: /work}
          resources:
            requests: {cpu: "1", memory: 256Mi}
            limits: {cpu: "1", memory: 1Gi}
          securityContext:
            allowPrivilegeEscalation: false
            readOnlyRootFilesystem: true
            capabilities: {drop: [ALL]}
          volumeMounts:
            - {name: config, mountPath: /etc/staff/conf.d, readOnly: true}
            - {name: archive, mountPath: /archive}
            - {name: work, mountPath: /work}
      volumes:
        - name: config
          configMap: {name: staff-reprocess}
        # The archive: raw/YYYY-MM-DD.dwp in, calibrated/ out.
        - name: archive
          persistentVolumeClaim: {claimName: staff-archive}
        # The day's input (a few hundred MB of raw packets at HBR) and its product: a day of HBR
        # is 38.9 M samples, about 1.9 GB of uncompressed netCDF (48 octets per sample).
        - name: work
          emptyDir: {sizeLimit: 4Gi}
