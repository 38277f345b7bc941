# undertow_supervisor (services/supervisor/supervisor_service.cpp)
log_level: info
dds:
  domain_id: 0                        # env UNDERTOW_DDS_DOMAIN / --domain override
  qos_file: ../dds/undertow_qos.xml   # relative to this file
  participant_profile: ""             # "" = localhost-only participant
  heartbeat_period_ms: 200
supervisor_service:
  campaign_config: ../campaign/paper.yaml   # the experiment (shared by every service)
  watch: [gateway, learning, synthesis, planner]   # heartbeats that must be alive to start
  startup_timeout_s: 30
  campaign_timeout_s: 600
  stage_timeouts:                           # each stage's bound [s]: past it the campaign fails (exit 1), typed
    learning_motion_s: 300                  # one basic motion or refinement copy learned
    signature_s: 60                         # a round's signature after its patterns
    plan_s: 60                              # a round's plan after its signature
    execution_s: 120                        # one execution (ff_fb, fb_only) with its repeats
  out_dir: out                              # report.json + CSVs (relative to the working directory)
  truth: true                               # model-based T* from the simulated plant (comparison only)
  state_dir: ""                             # durable state root ("" = none); the service uses <root>/supervisor;
                                            # env UNDERTOW_STATE_DIR (undertow_launch --state-dir) overrides;
                                            # relative = to the working directory
  start_resend_s: 0.25                      # re-send START (same id) at most this often while learning is idle [s]
  ownership_listen_s: 1.0                   # one campaign per arm: listen this long for another one before START [s]
# Prometheus exporter (services/metrics/include/undertow/service_metrics/service_metrics.hpp;
# port plan in deploy/prometheus/README.md). Env UNDERTOW_METRICS_PORT_BASE=B
# (undertow_launch --metrics-port-base B) overrides the port (B + 4; 0 = ephemeral).
metrics:
  enabled: true
  bind_address: 127.0.0.1
  port: 9468
