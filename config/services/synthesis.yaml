# undertow_synthesis (services/synthesis/synthesis_service.cpp)
log_level: info
dds:
  domain_id: 0                        # env UNDERTOW_DDS_DOMAIN / --domain override
  qos_file: ../dds/undertow_qos.xml   # relative to this file
  participant_profile: ""             # "" = localhost-only participant
  heartbeat_period_ms: 200
synthesis_service:
  campaign_config: ../campaign/paper.yaml   # path, motions, limits (shared by every service)
  path_id: paper
  state_dir: ""                             # durable state root ("" = none); the service uses <root>/synthesis;
                                            # env UNDERTOW_STATE_DIR (undertow_launch --state-dir) overrides;
                                            # relative = to the working directory
# Prometheus exporter (services/metrics/include/undertow/service_metrics/service_metrics.hpp;
# port plan in deploy/prometheus/README.md). Env UNDERTOW_METRICS_PORT_BASE=B
# (undertow_launch --metrics-port-base B) overrides the port (B + 2; 0 = ephemeral).
metrics:
  enabled: true
  bind_address: 127.0.0.1
  port: 9466
