# Prometheus for the vehicle/topside split (deploy/vehicle.yaml +
# deploy/topside.yaml). Prometheus runs topside, next to learning, synthesis,
# planner and supervisor (loopback), and scrapes the vehicle's gateway across
# the tether:
#
#   deploy/prometheus/start.sh --config deploy/prometheus/split.yml
#
# The vehicle address is the tether's (deploy/netns/tether_profiles.xml,
# subnet 0: 10.213.0.1 vehicle, 10.213.0.2 topside); deploy/vehicle.yaml
# binds the gateway's exporter to it (env UNDERTOW_METRICS_BIND_ADDRESS). A
# real tether uses a copy of this file with its own vehicle address, as it
# does for the DDS participant file.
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
          - 10.213.0.1:9464   # gateway, over the tether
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
