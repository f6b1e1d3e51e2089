# Prometheus scrape configuration for staffd (Debian package `prometheus`: copy to
# /etc/prometheus/prometheus.yml or pass --config.file). staffd serves /metrics on the address in
# its configuration (metrics.address, default 127.0.0.1:9464: loopback only, see docs/security.md).
# The transport tests derive their configuration from this file (they replace the target and the
# interval), so keep the two marked lines in this form.
global:
  scrape_interval: 5s      # staff.status is published every second; 5 s is plenty for dashboards
  evaluation_interval: 15s

# Alerting rules (input stale, rejections, gaps, publish drops, latency, target down), relative to
# this file. Point `alerting.alertmanagers` at your Alertmanager to have them notified; without one
# they are evaluated and shown on Prometheus's /alerts page.
rule_files:
  - alerts.yml

scrape_configs:
  - job_name: staffd
    metrics_path: /metrics
    static_configs:
      - targets: ["127.0.0.1:9464"]
        labels:
          service: staff-sc
