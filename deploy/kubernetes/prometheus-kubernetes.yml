# Prometheus configuration for staffd pods in Kubernetes (docs/deployment.md): the pods carry
# prometheus.io/scrape, /port and /path annotations (staffd.yaml). The job is named staffd and the
# spacecraft label copied, so deploy/prometheus/alerts.yml and the Grafana dashboard work as they
# are. Checked with `promtool check config` by tests/deploy.
global:
  scrape_interval: 5s
  evaluation_interval: 15s

rule_files:
  - ../prometheus/alerts.yml

scrape_configs:
  - job_name: staffd
    kubernetes_sd_configs:
      - role: pod
        namespaces: {names: [staff-sc]}
    relabel_configs:
      - source_labels: [__meta_kubernetes_pod_annotation_prometheus_io_scrape]
        action: keep
        regex: "true"
      - source_labels: [__meta_kubernetes_pod_label_app_kubernetes_io_name]
        action: keep
        regex: staffd
      - source_labels: [__meta_kubernetes_pod_annotation_prometheus_io_path]
        target_label: __metrics_path__
        regex: (.+)
      - source_labels: [__address__, __meta_kubernetes_pod_annotation_prometheus_io_port]
        action: replace
        regex: ([^:]+)(?::\d+)?;(\d+)
        replacement: $1:$2
        target_label: __address__
      - source_labels: [__meta_kubernetes_pod_name]
        target_label: pod
      - source_labels: [__meta_kubernetes_pod_label_staff_sc_spacecraft]
        target_label: stream_sc
      - target_label: service
        replacement: staff-sc
