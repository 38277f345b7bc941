# promtool test rules deploy/prometheus/alerts_test.yml (ctest prometheus_alert_rules_test).
# Each alert fires on the series that should raise it, and stays quiet on
# the normal course of a campaign.
rule_files:
  - alerts.yml

evaluation_interval: 1s

tests:
  # Tether lost: gateway heartbeat lost for 2 s -> fires; back -> resolves.
  - interval: 1s
    input_series:
      - series: 'undertow_supervisor_peer_healthy{service="supervisor",peer="gateway",deployment="split",host="topside",job="undertow-topside",instance="127.0.0.1:9468"}'
        values: '1 1 1 0 0 0 0 1 1'
      - series: 'up{job="undertow-vehicle",instance="10.213.0.1:9464",deployment="split",host="vehicle"}'
        values: '1 1 1 0 0 0 0 0 0 0 0 0 0 0 0 0'
    alert_rule_test:
      - eval_time: 2s
        alertname: UndertowTetherLost
        exp_alerts: []
      - eval_time: 5s
        alertname: UndertowTetherLost
        exp_alerts:
          - exp_labels: {severity: critical, deployment: split}
            exp_annotations:
              summary: "split: the supervisor hears no gateway heartbeat (tether or gateway lost)"
      - eval_time: 8s
        alertname: UndertowTetherLost
        exp_alerts: []
      - eval_time: 8s
        alertname: UndertowVehicleUnreachable
        exp_alerts: []
      - eval_time: 14s
        alertname: UndertowVehicleUnreachable
        exp_alerts:
          - exp_labels: {severity: critical, job: undertow-vehicle, instance: "10.213.0.1:9464", deployment: split, host: vehicle}
            exp_annotations:
              summary: "vehicle 10.213.0.1:9464 not scraped over the tether for 10 s"

  # Watchdog hold: the counter steps from 0 to 1.
  - interval: 1s
    input_series:
      - series: 'undertow_gateway_trials_aborted_total{service="gateway",reason="watchdog",deployment="local",host="local",job="undertow-local",instance="127.0.0.1:9464"}'
        values: '0 0 0 1 1 1'
      - series: 'undertow_gateway_trials_aborted_total{service="gateway",reason="estop",deployment="local",host="local",job="undertow-local",instance="127.0.0.1:9464"}'
        values: '0 0 0 0 0 0'
    alert_rule_test:
      - eval_time: 2s
        alertname: UndertowWatchdogHold
        exp_alerts: []
      - eval_time: 5s
        alertname: UndertowWatchdogHold
        exp_alerts:
          - exp_labels: {severity: critical, service: gateway, reason: watchdog, deployment: local, host: local, job: undertow-local, instance: "127.0.0.1:9464"}
            exp_annotations:
              summary: "local: 1 trial(s) held by the gateway watchdog in the last minute"

  # ILC: motion 1 converges (13.9 mm -> 0.1 mm), motion 2 diverges (5 mm -> 9 mm).
  - interval: 1s
    input_series:
      - series: 'undertow_learning_rms_error_meters{service="learning",motion="1",deployment="local",host="local",job="undertow-local",instance="127.0.0.1:9465"}'
        values: '0 0.0139 0.004 0.001 0.0001'
      - series: 'undertow_learning_iteration_rms_error_meters{service="learning",motion="1",iteration="1",deployment="local",host="local",job="undertow-local",instance="127.0.0.1:9465"}'
        values: '0 0.0139 0.0139 0.0139 0.0139'
      - series: 'undertow_learning_iteration{service="learning",motion="1",deployment="local",host="local",job="undertow-local",instance="127.0.0.1:9465"}'
        values: '0 1 2 3 4'
      - series: 'undertow_learning_rms_error_meters{service="learning",motion="2",deployment="local",host="local",job="undertow-local",instance="127.0.0.1:9465"}'
        values: '0 0.005 0.006 0.009 0.009'
      - series: 'undertow_learning_iteration_rms_error_meters{service="learning",motion="2",iteration="1",deployment="local",host="local",job="undertow-local",instance="127.0.0.1:9465"}'
        values: '0 0.005 0.005 0.005 0.005'
      - series: 'undertow_learning_iteration{service="learning",motion="2",deployment="local",host="local",job="undertow-local",instance="127.0.0.1:9465"}'
        values: '0 1 2 3 4'
    alert_rule_test:
      - eval_time: 0s
        alertname: UndertowIlcDiverging
        exp_alerts: []
      - eval_time: 2s
        alertname: UndertowIlcDiverging
        exp_alerts: []
      - eval_time: 4s
        alertname: UndertowIlcDiverging
        exp_alerts:
          - exp_labels: {severity: warning, service: learning, motion: "2", deployment: local, host: local, job: undertow-local, instance: "127.0.0.1:9465"}
            exp_annotations:
              summary: "local: ILC of motion 2 diverging, RMS 0.0090 m, above 1.5x its first trial"

  # Saturation: joint 2 at its limit 300 samples in a minute; joint 1 only 20.
  - interval: 10s
    input_series:
      - series: 'undertow_gateway_saturated_samples_total{service="gateway",joint="1",deployment="local",host="local",job="undertow-local",instance="127.0.0.1:9464"}'
        values: '0 10 20 20 20 20 20'
      - series: 'undertow_gateway_saturated_samples_total{service="gateway",joint="2",deployment="local",host="local",job="undertow-local",instance="127.0.0.1:9464"}'
        values: '0 100 200 300 300 300 300'
    alert_rule_test:
      - eval_time: 60s
        alertname: UndertowCurrentSaturation
        exp_alerts:
          - exp_labels: {severity: warning, service: gateway, joint: "2", deployment: local, host: local, job: undertow-local, instance: "127.0.0.1:9464"}
            exp_annotations:
              summary: "local: joint 2 at its current limit for 300 samples in the last minute"

  # A service down for 10 s; a peer lost for 5 s; a failed campaign.
  - interval: 1s
    input_series:
      - series: 'up{job="undertow-local",instance="127.0.0.1:9466",deployment="local",host="local"}'
        values: '1 1 0 0 0 0 0 0 0 0 0 0 0 0 0'
      - series: 'up{job="undertow-local",instance="127.0.0.1:9467",deployment="local",host="local"}'
        values: '1 1 1 1 1 1 1 1 1 1 1 1 1 1 1'
      - series: 'undertow_supervisor_peer_healthy{service="supervisor",peer="synthesis",deployment="local",host="local",job="undertow-local",instance="127.0.0.1:9468"}'
        values: '1 1 0 0 0 0 0 0 0 0 0 0 0 0 0'
      - series: 'undertow_supervisor_campaign_state{service="supervisor",state="failed",deployment="local",host="local",job="undertow-local",instance="127.0.0.1:9468"}'
        values: '0 0 0 0 0 0 0 0 1 1 1 1 1 1 1'
    alert_rule_test:
      - eval_time: 5s
        alertname: UndertowServiceDown
        exp_alerts: []
      - eval_time: 13s
        alertname: UndertowServiceDown
        exp_alerts:
          - exp_labels: {severity: warning, job: undertow-local, instance: "127.0.0.1:9466", deployment: local, host: local}
            exp_annotations:
              summary: "local: 127.0.0.1:9466 (local) not scraped for 10 s"
      - eval_time: 8s
        alertname: UndertowPeerLost
        exp_alerts:
          - exp_labels: {severity: warning, service: supervisor, peer: synthesis, deployment: local, host: local, job: undertow-local, instance: "127.0.0.1:9468"}
            exp_annotations:
              summary: "local: the supervisor hears no heartbeat of synthesis"
      - eval_time: 7s
        alertname: UndertowCampaignFailed
        exp_alerts: []
      - eval_time: 9s
        alertname: UndertowCampaignFailed
        exp_alerts:
          - exp_labels: {severity: critical, service: supervisor, state: failed, deployment: local, host: local, job: undertow-local, instance: "127.0.0.1:9468"}
            exp_annotations:
              summary: "local: the campaign failed (supervisor log: msg=\"campaign failed\")"

  # Refinement: campaign 7 rolled a round back, campaign 8 did not.
  - interval: 1s
    input_series:
      - series: 'undertow_supervisor_campaign_figure{service="supervisor",campaign="7",figure="refinement_rollbacks",deployment="local",host="local",job="undertow-local",instance="127.0.0.1:9468"}'
        values: '1 1 1'
      - series: 'undertow_supervisor_campaign_figure{service="supervisor",campaign="8",figure="refinement_rollbacks",deployment="local",host="local",job="undertow-local",instance="127.0.0.1:9468"}'
        values: '0 0 0'
    alert_rule_test:
      - eval_time: 1s
        alertname: UndertowRefinementRolledBack
        exp_alerts:
          - exp_labels: {severity: warning, service: supervisor, campaign: "7", figure: refinement_rollbacks, deployment: local, host: local, job: undertow-local, instance: "127.0.0.1:9468"}
            exp_annotations:
              summary: "local: campaign 7 rolled back 1 refinement round(s)"
