# The vehicle side of a tether deployment: the gateway only, next to the arm.
#   undertow_launch --profile deploy/vehicle.yaml [--participant-file F --participant-profile P]
# No wait_for service: the launcher runs until SIGTERM (systemd stop) and
# restarts the gateway if it crashes (signal, or an exit code outside exit_codes.hpp's 0-4).
deployment: vehicle
domain_id: 42
wait_for: ""
stop_timeout_s: 5
# The tether participant (UDPv4 on the tether address only, no shared memory,
# 4 MiB buffers, no multicast) with this tether's addresses: made once per
# vehicle from the template deploy/tether/tether.xml,
#   deploy/tether/fill_addresses.sh VEHICLE_IP TOPSIDE_IP > /etc/undertow/tether.xml
# (--participant-file overrides; the tests use the netns test bench's addresses).
participant_file: /etc/undertow/tether.xml
participant_profile: tether_secure_vehicle   # 8192-byte messages: room for the security handshake
# The gateway's metrics where the topside Prometheus reaches them over the
# tether (deploy/prometheus/split.yml scrapes the vehicle's tether address,
# port 9464): every address of the vehicle. To listen on the tether address
# alone, give it per host: --metrics-bind-address A, or env
# UNDERTOW_METRICS_BIND_ADDRESS=A for the launcher (systemctl edit
# undertow@vehicle: Environment=...), which win over this key.
metrics_bind_address: 0.0.0.0
env:                     # the tether's timing: 40 ms heartbeats, the gateway's watchdog holds after 150 ms of topside silence
  UNDERTOW_DDS_HEARTBEAT_PERIOD_MS: "40"
  UNDERTOW_GATEWAY_WATCHDOG_TIMEOUT_MS: "150"
  # The gateway's DDS threads (discovery, the security handshake, the e-stop's
  # reader) at SCHED_FIFO 10, above every normal process and below the control
  # loop's realtime_priority (the unit's LimitRTPRIO=60 permits it; elsewhere a
  # warning and the normal scheduler): a fresh `undertow estop` is discovered and
  # authenticated on a busy vehicle computer too (docs/operations.md 1b).
  UNDERTOW_DDS_THREAD_PRIORITY: "10"
# DDS-Security on by default (deploy/security/README.md): this side's
# certificate, key, CA and signed governance/permissions from this directory
# (deploy/security/make_pki.sh makes a test PKI; a real vehicle uses its own
# CA). --security-dir overrides it; --no-security (with --participant-profile
# tether_vehicle, 1400-byte messages) runs without, e.g. on a closed test bench.
security_dir: /etc/undertow/pki
restart: {policy: on-crash, max_restarts: 10, backoff_ms: 500}
services:
  - {name: gateway, config: ../config/services/gateway.yaml}
