# Prometheus for the vehicle/topside split (deploy/vehicle.yaml +
# deploy/topside.yaml). Prometheus runs topside, next to learning, synthesis,
# planner and supervisor (loopback), and scrapes the vehicle's gateway across
# the tether:
#
#   deploy/prometheus/start.sh --config deploy/prometheus/split.yml --vehicle VEHICLE_IP
#
# A template: VEHICLE_TETHER_IP stands for the vehicle's tether address (the
# placeholder of deploy/tether/tether.xml); start.sh --vehicle writes a copy
# with the address into its data directory and runs that (or:
# deploy/tether/fill_addresses.sh VEHICLE_IP TOPSIDE_IP split.yml, with
# rule_files pointing at alerts.yml). deploy/vehicle.yaml has the gateway's
# exporter listen on every vehicle address (metrics_bind_address 0.0.0.0).
# Each target once (no series scraped twice); jobs undertow-vehicle and
# undertow-topside, both deployment=split. The gateway is scraped every 2 s
# (~30 KB per scrape on the tether), the topside every 1 s.
global:
  scrape_interval: 1s
  scrape_timeout: 900ms
  evaluation_interval: 1s

rule_files:
  - alerts.yml

scrape_configs:
  - job_name: undertow-vehicle
    scrape_interval: 2s
    scrape_timeout: 1500ms
    static_configs:
      - targets:
          - VEHICLE_TETHER_IP:9464   # gateway, over the tether (start.sh --vehicle IP fills it in)
        labels:
          deployment: split
          host: vehicle

  - job_name: undertow-topside
    static_configs:
      - targets:
          - 127.0.0.1:9465   # learning
          - 127.0.0.1:9466   # synthesis
          - 127.0.0.1:9467   # planner
          - 127.0.0.1:9468   # supervisor
        labels:
          deployment: split
          host: topside
