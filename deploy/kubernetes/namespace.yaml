apiVersion: v1
kind: Namespace
metadata:
  name: staff-sc
  labels: {app.kubernetes.io/part-of: staff-sc}
