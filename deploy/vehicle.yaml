# The vehicle side of a tether deployment: the gateway only, next to the arm.
#   undertow_launch --profile deploy/vehicle.yaml [--participant-file F --participant-profile P]
# No wait_for service: the launcher runs until SIGTERM (systemd stop) and
# restarts the gateway if it crashes (signal, or an exit code outside exit_codes.hpp's 0-4).
deployment: vehicle
domain_id: 42
wait_for: ""
stop_timeout_s: 5
# The tether participant (UDPv4 on the tether address only, no shared memory,
# 4 MiB buffers, no multicast): written for netns subnet 0 (10.213.0.1 vehicle,
# 10.213.0.2 topside); a real tether uses its own copy with its addresses
# (--participant-file overrides this one).
participant_file: netns/tether_profiles.xml
participant_profile: tether_secure_vehicle   # 8192-byte messages: room for the security handshake
env:                     # the tether's timing: 40 ms heartbeats, the gateway's watchdog holds after 150 ms of topside silence
  UNDERTOW_DDS_HEARTBEAT_PERIOD_MS: "40"
  UNDERTOW_GATEWAY_WATCHDOG_TIMEOUT_MS: "150"
  # the gateway's metrics on the tether address, for the topside Prometheus
  # (deploy/prometheus/split.yml scrapes 10.213.0.1:9464); a real tether sets its own
  UNDERTOW_METRICS_BIND_ADDRESS: "10.213.0.1"
# DDS-Security on by default (deploy/security/README.md): this side's
# certificate, key, CA and signed governance/permissions from this directory
# (deploy/security/make_pki.sh makes a test PKI; a real vehicle uses its own
# CA). --security-dir overrides it; --no-security (with --participant-profile
# tether_vehicle, 1400-byte messages) runs without, e.g. on a closed test bench.
security_dir: /etc/undertow/pki
restart: {policy: on-crash, max_restarts: 10, backoff_ms: 500}
services:
  - {name: gateway, config: ../config/services/gateway.yaml}
