# The whole campaign on the 6-joint arm (config/arm/six_joint.xml, proportions of a Reach
# Bravo 7) along a position + orientation path (the tool's pose: 6 task dimensions, square,
# IK per sample with exact rates). Same method and keys as paper.yaml.
campaign:
  gateway_config: ../gateway/six_joint.yaml
  seed: 1                    # the simulated arm's noise for this campaign (replaces the gateway file's mujoco.seed;
                             # scripts/seed_sweep varies it); a real arm has none

  arm:
    model: ../arm/six_joint.xml  # MJCF; kinematics from its bodies (the same chain as six_joint.urdf)
    q_start: [-0.33, 0.45, -1.15, 0.0, 0.6, 0.0]   # [rad] IK start for the path's first pose

  path:
    kind: pose_line            # the tool across the front (0.4 m) turning 0.7 rad in yaw, 0.2 in roll
    duration_s: 1.8
    from: {position_m: [0.58, -0.20, 0.42], rpy_rad: [0.0, 0.4, -0.35]}
    to: {position_m: [0.58, 0.20, 0.42], rpy_rad: [0.2, 0.4, 0.35]}

  base_dt_s: 0.0025

  motions:
    - {id: r1, scale: uniform, k: 1.0}
    - {id: r2, scale: uniform, k: 3.0}
    - {id: r3, scale: uniform, k: 1.5}
    - {id: r4, scale: polynomial, coeffs: [0.0, 1.0, 0.2]}

  trial:
    period_s: 0.001
    kp: [60.0, 60.0, 60.0, 30.0, 30.0, 30.0]   # [A/rad] joints 1-3 ~2-3.5 Hz (30 / 15: T_opt / T* 1.059)
    kd: [5.0, 5.0, 5.0, 2.0, 2.0, 2.0]          # [A/(rad/s)] damping ~0.6-0.9 with the rotors' armature. Yaw 5.0,
                                                # not 6.0: its PD's answer to the encoder's quantisation and noise
                                                # (FF+FB minus plan: 0.12 A rms, +-0.36 A peak at 6.0 with the gateway's
                                                # 100 Hz velocity filter) clamped the FF+FB at the 1.2 A drive limit for
                                                # 47-59 samples per seed; 5.0 with 50 Hz (gateway/six_joint.yaml):
                                                # 0.064 A rms, +0.23 A peak
    current_limit_A: [1.2, 1.2, 1.2, 1.2, 1.2, 1.2]
    q_min: [-3.0, -1.55, -2.75, -3.0, -1.95, -3.0]
    q_max: [3.0, 1.55, 0.25, 3.0, 1.95, 3.0]
    qd_max: [6.0, 6.0, 6.0, 6.0, 6.0, 6.0]
    saturation: clamp

  learning:
    iterations: 15
    tolerance_mm: 0
    max_retries: 2
    average_last: 5
    dwell_s: 0.3
    ilc:
      phi: [30.0, 30.0, 30.0, 15.0, 15.0, 15.0]    # half the feedback gains, as paper.yaml
      gamma: [3.0, 2.5, 2.5, 1.0, 1.0, 1.0]
      shift_samples: 3
      q_cutoff_hz: 5              # 10 Hz (paper.yaml) left the yaw joint's learned f3 ringing +-1.5 % after the start:
                                  # the plant's peak current along the plan 1.036 -> 1.030 x (seed 1, synthesis below)
      q_order: 2

  synthesis:                 # docs/maths.md 5d-5f; README "Other arms" has the figures and what was tried
    # Windows: paper.yaml's approach side (0.45) fitted M0 where the wrist roll's current is its
    # coupling to the other joints, not M0 q1'' (its learned f3 2.4 x the plant's coming to rest:
    # T_opt / T* 1.044); 0.15 on both sides: 1.007, the yaw at 1.020-1.029 x its limit along the
    # plan (seeds 1-5; seed 3: the learned f4 0.005 A off in the approach blend, ~1.58 s of base
    # time, x 5 there). Approach 0.2 / 0.2: 1.018-1.021 (seeds 1-3); with the yaw's kd 5.0 and
    # 50 Hz 1.009-1.018 but T_opt / T* 1.011; departure 0.2 / 0.25 (as compact4.yaml): 1.008-1.009.
    rest_model: {model_fraction: 0.2, fit_fraction: 0.25, approach_model_fraction: 0.2, approach_fit_fraction: 0.2,
                 rank_tolerance: 0.003}
    viscous: joint
    # The learned patterns lead the arm's current: the yaw joint's B came out 6 % above the
    # plant's, 0.5 % with a 2 ms delay; peak current along the plan 1.030 (0) -> 1.023 (1.5 ms,
    # the gateway's 1-period delay + half a period of hold) -> 1.020 (2 ms) x the limit
    # (0.15 windows, kd 6.0, 100 Hz; with kd 5.0, 50 Hz, approach 0.2 / 0.2, 1.5 / 2.5 ms moved
    # it by <= 0.3 %).
    feedforward_delay_s: 0.002
    # As paper.yaml: a local cubic over +/-0.15 s of base time through the learned f4 (only r4
    # carries it): the yaw's true peak 1.008-1.012 -> 1.002-1.006 x (seeds 1-5, with all of the
    # above); with the earlier windows, gains and filter it alone gave 1.018-1.021, 45-57 samples.
    f4_smoothing_s: 0.15

  planner:
    # The yaw's plan limit leaves 0.22 A of its 1.2 A drive for the feedback (the other joints
    # 0.2 A and below 0.9 x their limit along the plan): with 1.0 A its FF+FB still met the clamp
    # for 0-1 samples per seed (kd 5.0, 50 Hz). T* is planned with the same limits.
    current_limit_A: [0.98, 1.0, 1.0, 1.0, 1.0, 1.0]
    solver: reachability
    joint_velocity_max: [5.0, 5.0, 5.0, 5.0, 5.0, 5.0]
    max_condition: 1.0e6
