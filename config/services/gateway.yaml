# undertow_gateway (services/gateway): trial requests -> TrialRunner -> results.
log_level: info
dds:
  domain_id: 0                        # env UNDERTOW_DDS_DOMAIN / --domain override
  qos_file: ../dds/undertow_qos.xml   # relative to this file
  participant_profile: ""             # "" = localhost-only participant
  heartbeat_period_ms: 200
gateway_service:
  arm_name: arm                          # the arm this gateway serves (several arms on one domain: each its
                                         # own name, a-z 0-9 _ -); a campaign names it (campaign.arm_name)
  claim_lease_ms: 3000                   # one campaign at a time: the claim of a campaign silent this long
                                         # expires (gateway/arm_claim.hpp); its RELEASE frees it at once
  core_config: ../gateway/gateway.yaml   # gateway core + backend (MuJoCo) section
  joint_state_period_ms: 100             # idle joint-state publishing period
  # Joint state during trials from a thread of its own [Hz] (0 = only at each trial's start and
  # end). Off here: at 50 Hz the tether tests (netns_campaign_lossy_test, _cut_test; 150 ms watchdog, load ~9)
  # saw watchdog holds on a tether that was not cut, not yet understood; 50 for a bench or the CLI.
  joint_state_rate_hz: 0
  arm_model: ../arm/paper_arm.xml        # the arm's MJCF/URDF for the tracking-error metric when no campaign
                                         # is known (with UNDERTOW_CAMPAIGN_CONFIG / --campaign: its arm)
# Prometheus exporter (services/metrics/include/undertow/service_metrics/service_metrics.hpp;
# port plan in deploy/prometheus/README.md). Env UNDERTOW_METRICS_PORT_BASE=B
# (undertow_launch --metrics-port-base B) overrides the port (B + 0; 0 = ephemeral).
metrics:
  enabled: true
  bind_address: 127.0.0.1
  port: 9464
