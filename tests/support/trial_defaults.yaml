# Gains and limits the tests build their TrialRequests from
# (gateway::makeTrialRequest); test-only: what a campaign runs is its own
# `trial:` section (config/campaign/*.yaml).
gateway:
  backend: mujoco
  # The paper arm.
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
