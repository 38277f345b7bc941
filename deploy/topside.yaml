# The topside side of a tether deployment: learning, synthesis, planner and
# supervisor on the support ship.
#   undertow_launch --profile deploy/topside.yaml [--state-dir DIR] [--out DIR]
#                   [--participant-file F --participant-profile P]
# The campaign ends when the supervisor exits; a service killed by a signal (or
# exiting with a code outside exit_codes.hpp's 0-4) is restarted and resumes from its
# durable state in <state_dir>/<service> (the supervisor resumes the same
# campaign, see deploy/README.md "Crash and resume").
deployment: topside
domain_id: 42
wait_for: supervisor
stop_timeout_s: 5
state_dir: /var/lib/undertow   # --state-dir overrides (systemd: StateDirectory=undertow)
participant_file: /etc/undertow/tether.xml   # this tether's (deploy/tether/fill_addresses.sh, see vehicle.yaml); --participant-file overrides
participant_profile: tether_secure_topside   # 8192-byte messages: room for the security handshake
env:                     # 40 ms heartbeats: what the vehicle's 150 ms watchdog expects
  UNDERTOW_DDS_HEARTBEAT_PERIOD_MS: "40"
# DDS-Security on by default (deploy/security/README.md): this side's
# certificate, key, CA and signed governance/permissions from this directory
# (deploy/security/make_pki.sh makes a test PKI; a real vehicle uses its own
# CA). --security-dir overrides it; --no-security (with --participant-profile
# tether_topside, 1400-byte messages) runs without, e.g. on a closed test bench.
security_dir: /etc/undertow/pki
restart: {policy: on-crash, max_restarts: 10, backoff_ms: 500}
services:                # started in this order
  - {name: synthesis, config: ../config/services/synthesis.yaml}
  - {name: planner, config: ../config/services/planner.yaml}
  - {name: learning, config: ../config/services/learning.yaml}
  - {name: supervisor, config: ../config/services/supervisor.yaml}
