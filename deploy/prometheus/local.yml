# Prometheus for deploy/local.yaml: every service on this host (port plan:
# README.md here). Prometheus runs on the same host:
#
#   deploy/prometheus/start.sh                       (this file, consoles, alerts)
#   prometheus --config.file=deploy/prometheus/local.yml ...   (by hand, see README.md)
#
# One job, each target once: no series is scraped twice. Targets carry
# `deployment` and `host` labels, never `service` (the services export that
# label themselves; a target label of that name would rename it). The
# dashboards (consoles/, deploy/grafana/undertow.json) select
# job=~"undertow-.*" and template by `deployment`.
# A fast-mode campaign takes ~4 s: a 1 s scrape sees its stages; the
# campaign's result is in the undertow_supervisor_campaign_* gauges anyway.
global:
  scrape_interval: 1s
  scrape_timeout: 900ms
  evaluation_interval: 1s

rule_files:
  - alerts.yml

scrape_configs:
  - job_name: undertow-local
    static_configs:
      - targets:
          - 127.0.0.1:9464   # gateway
          - 127.0.0.1:9465   # learning
          - 127.0.0.1:9466   # synthesis
          - 127.0.0.1:9467   # planner
          - 127.0.0.1:9468   # supervisor
        labels:
          deployment: local
          host: local
