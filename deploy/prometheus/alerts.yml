# Alert rules for undertow, loaded by local.yml and split.yml (rule_files).
# Tested with `promtool test rules deploy/prometheus/alerts_test.yml`
# (ctest prometheus_alert_rules_test). Prometheus' own /alerts page lists them;
# no Alertmanager is configured (add one under `alerting:` to be paged).
#
# Every alert carries labels severity (critical: the arm is or may be in the
# safe hold / the campaign cannot go on; warning: look at it) and deployment,
# and an annotation `summary` with the figures.
groups:
  - name: undertow
    rules:
      # The supervisor no longer hears the gateway's DDS heartbeat: on the
      # split deployment that is the tether (the gateway's watchdog holds the
      # arm 150 ms after it stops hearing topside).
      - alert: UndertowTetherLost
        expr: max by (deployment) (undertow_supervisor_peer_healthy{peer="gateway"}) == 0
        for: 2s
        labels:
          severity: critical
        annotations:
          summary: "{{ $labels.deployment }}: the supervisor hears no gateway heartbeat (tether or gateway lost)"
      # The topside Prometheus cannot scrape the vehicle (tether down, or the
      # gateway's exporter not on the tether address).
      - alert: UndertowVehicleUnreachable
        expr: up{job="undertow-vehicle"} == 0
        for: 10s
        labels:
          severity: critical
        annotations:
          summary: "vehicle {{ $labels.instance }} not scraped over the tether for 10 s"
      # The gateway's watchdog stopped a trial and held the arm (no topside
      # heartbeat within watchdog.timeout_ms).
      - alert: UndertowWatchdogHold
        expr: increase(undertow_gateway_trials_aborted_total{reason="watchdog"}[1m]) > 0
        labels:
          severity: critical
        annotations:
          summary: "{{ $labels.deployment }}: {{ $value | printf \"%.0f\" }} trial(s) held by the gateway watchdog in the last minute"
      # ILC made a motion worse than no learning: the latest trial's RMS error
      # is 1.5x the campaign's first trial of that motion (the first trial is
      # the motion without a learned feedforward).
      - alert: UndertowIlcDiverging
        expr: |
          undertow_learning_rms_error_meters
            > ignoring(iteration) 1.5 * undertow_learning_iteration_rms_error_meters{iteration="1"}
          and undertow_learning_iteration >= 2
        labels:
          severity: warning
        annotations:
          summary: "{{ $labels.deployment }}: ILC of motion {{ $labels.motion }} diverging, RMS {{ $value | printf \"%.4f\" }} m, above 1.5x its first trial"
      # Commanded current at a joint's limit for more than 200 control periods
      # (0.2 s at 1 kHz) in a minute: the feedforward does not fit the limits
      # (a time-optimal plan touches them, it does not ride them).
      - alert: UndertowCurrentSaturation
        expr: increase(undertow_gateway_saturated_samples_total[1m]) > 200
        labels:
          severity: warning
        annotations:
          summary: "{{ $labels.deployment }}: joint {{ $labels.joint }} at its current limit for {{ $value | printf \"%.0f\" }} samples in the last minute"
      # A service's exporter does not answer (process down, restarting, or
      # its port taken).
      - alert: UndertowServiceDown
        expr: up{job=~"undertow-.*"} == 0
        for: 10s
        labels:
          severity: warning
        annotations:
          summary: "{{ $labels.deployment }}: {{ $labels.instance }} ({{ $labels.host }}) not scraped for 10 s"
      # The supervisor has lost the heartbeat of a topside service.
      - alert: UndertowPeerLost
        expr: undertow_supervisor_peer_healthy{peer!="gateway"} == 0
        for: 5s
        labels:
          severity: warning
        annotations:
          summary: "{{ $labels.deployment }}: the supervisor hears no heartbeat of {{ $labels.peer }}"
      - alert: UndertowCampaignFailed
        expr: undertow_supervisor_campaign_state{state="failed"} == 1
        labels:
          severity: critical
        annotations:
          summary: "{{ $labels.deployment }}: the campaign failed (supervisor log: msg=\"campaign failed\")"
      # A refinement round of the last campaign was rolled back (its executed
      # optimum was worse than the one before): the campaign figure
      # refinement_rollbacks (campaign_metrics.hpp) is above 0.
      - alert: UndertowRefinementRolledBack
        expr: undertow_supervisor_campaign_figure{figure="refinement_rollbacks"} > 0
        labels:
          severity: warning
        annotations:
          summary: "{{ $labels.deployment }}: campaign {{ $labels.campaign }} rolled back {{ $value | printf \"%.0f\" }} refinement round(s)"
