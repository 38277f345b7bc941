# Gateway core for the 6-joint arm (as gateway.yaml, another plant).
gateway:
  backend: mujoco          # hardware backend by name: mujoco (simulated) or bpl (gateway_bpl.yaml)
  clock: fast              # fast (deterministic, as fast as possible) | realtime (wall clock)
  hold_time_s: 0.5         # safe hold after an abort: FF off, PD to the abort position, current limited
  realtime_priority: 0     # realtime clock only: SCHED_FIFO priority 1..99 of the loop (0 = normal scheduler)
  lock_memory: false       # realtime clock only: mlockall before the loop
  mujoco:
    plant_config: ../arm/six_joint.yaml     # relative to this file
    seed: 1
    noise_stream: per_trial              # per_trial: a re-executed trial is bit-identical | continuous
    encoder:
      enabled: true
      counts_per_rev: 65536              # at the joint (2^16)
      noise_counts: 0.3                  # std dev before rounding
    velocity_cutoff_hz: 50               # low-pass on the encoder difference; 50 Hz, not 100: the yaw's PD
                                         # answered the 2^16-count encoder's steps with +-0.2-0.36 A sample to
                                         # sample, at the drive limit with a plan at its limit (campaign/six_joint.yaml)
    current_noise:
      enabled: true
      stddev_A: 0.002
    command_delay_periods: 1
