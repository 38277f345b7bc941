# undertow_learning (services/learning/learning_service.cpp)
log_level: info
dds:
  domain_id: 0                        # env UNDERTOW_DDS_DOMAIN / --domain override
  qos_file: ../dds/undertow_qos.xml   # relative to this file
  participant_profile: ""             # "" = localhost-only participant
  heartbeat_period_ms: 200
learning_service:
  campaign_config: ../campaign/paper.yaml   # path, motions, gains, limits (shared by every service)
  trial_timeout_ms: 30000                   # wait for a result beyond the trial's own duration
  state_dir: ""                             # durable state root ("" = none); the service uses <root>/learning;
                                            # env UNDERTOW_STATE_DIR (undertow_launch --state-dir) overrides;
                                            # relative = to the working directory
# Prometheus exporter (services/metrics/include/undertow/service_metrics/service_metrics.hpp;
# port plan in deploy/prometheus/README.md). Env UNDERTOW_METRICS_PORT_BASE=B
# (undertow_launch --metrics-port-base B) overrides the port (B + 1; 0 = ephemeral).
metrics:
  enabled: true
  bind_address: 127.0.0.1
  port: 9465
