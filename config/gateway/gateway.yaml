# Gateway core (undertow::gateway::GatewayConfig + the backend's own section).
gateway:
  backend: mujoco          # hardware backend by name: mujoco (simulated) or bpl (gateway_bpl.yaml)
  clock: fast              # fast (deterministic, as fast as possible) | realtime (wall clock)
  hold_time_s: 0.5         # safe hold after an abort: FF off, PD to the abort position, current limited
  realtime_priority: 0     # realtime clock only: SCHED_FIFO priority 1..99 of the loop (0 = normal scheduler)
  lock_memory: false       # realtime clock only: mlockall before the loop
  # Starting values for clients building TrialRequests (makeTrialRequest); the paper arm.
  # Current limits are the paper's (19). Joint limits bracket path (16) (q1 in +/-0.83,
  # q2 in [0.43, 0.70], q3 in [-1.94, -1.20] rad) with a wide margin.
  trial_defaults:
    period_s: 0.001
    kp_A_per_rad: [3.0, 3.0, 3.0]
    kd_A_s_per_rad: [0.15, 0.15, 0.15]
    u_min_A: [-1.0, -1.0, -1.0]
    u_max_A: [1.0, 1.0, 1.0]
    q_min_rad: [-2.0, -0.6, -2.8]
    q_max_rad: [2.0, 1.8, -0.2]
    qd_max_rad_s: [8.0, 8.0, 8.0]
    saturation_policy: clamp
  mujoco:
    plant_config: ../arm/paper_arm.yaml   # relative to this file
    seed: 1
    noise_stream: per_trial              # per_trial: a re-executed trial is bit-identical | continuous
    encoder:
      enabled: true
      counts_per_rev: 65536              # at the joint (2^16)
      noise_counts: 0.3                  # std dev before rounding
    velocity_cutoff_hz: 100              # low-pass on the encoder difference
    current_noise:
      enabled: true
      stddev_A: 0.002
    command_delay_periods: 1
