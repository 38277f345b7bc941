# Every service on this host, separate processes, localhost-only DDS.
#   build/services/launcher/undertow_launch --profile deploy/local.yaml [--state-dir DIR]
deployment: local
domain_id: 42            # every service gets --domain 42 (the launcher's --domain overrides)
wait_for: supervisor     # the campaign ends when the supervisor exits; the others are then stopped
stop_timeout_s: 5
# No durable state by default (state_dir ""); with --state-dir DIR a crashed
# service is restarted and resumes (deploy/README.md "Crash and resume"; the
# default localhost participant uses shared memory, which Fast DDS 2.9 does
# not always recover after a kill -9: add env: {UNDERTOW_DDS_SHARED_MEMORY: "0"}
# for crash-prone runs, see there).
restart: {policy: on-crash, max_restarts: 5, backoff_ms: 100}
services:                # started in this order
  - {name: gateway, config: ../config/services/gateway.yaml}
  - {name: synthesis, config: ../config/services/synthesis.yaml}
  - {name: planner, config: ../config/services/planner.yaml}
  - {name: learning, config: ../config/services/learning.yaml}
  - {name: supervisor, config: ../config/services/supervisor.yaml}
