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
    kd: [6.0, 5.0, 5.0, 2.0, 2.0, 2.0]          # [A/(rad/s)] damping ~0.7-0.9 with the rotors' armature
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

  synthesis:                 # docs/maths.md 5d-5f; seed 1 (README "Other arms"): T_opt / T* 1.034 -> 1.006, the
                             # plant's peak current along the plan 1.113 -> 1.020 x the limit (yaw joint)
    # Symmetric windows: paper.yaml's approach side (0.45) fitted M0 where the wrist roll's current
    # is its coupling to the other joints, not M0 q1'' (its learned f3 2.4 x the plant's coming to
    # rest: T_opt / T* 1.044); 0.15 on both sides: 1.007.
    rest_model: {model_fraction: 0.15, fit_fraction: 0.15, approach_model_fraction: 0.15, approach_fit_fraction: 0.15,
                 rank_tolerance: 0.003}
    viscous: joint
    # The learned patterns lead the arm's current: the yaw joint's B came out 6 % above the
    # plant's, 0.5 % with a 2 ms delay; peak current along the plan 1.030 (0) -> 1.023 (1.5 ms,
    # the gateway's 1-period delay + half a period of hold) -> 1.020 (2 ms) x the limit.
    feedforward_delay_s: 0.002

  planner:
    current_limit_A: [1.0, 1.0, 1.0, 1.0, 1.0, 1.0]
    solver: reachability
    joint_velocity_max: [5.0, 5.0, 5.0, 5.0, 5.0, 5.0]
    max_condition: 1.0e6
