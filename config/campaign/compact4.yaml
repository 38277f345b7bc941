# The whole campaign on the compact 4-joint arm (config/arm/compact4.xml, a Reach Alpha 5
# like arm: yaw, two pitches with link offsets, wrist roll). Same method and keys as
# paper.yaml; the arm, its path and its gains differ. The tip is on the roll axis, so on a
# position path the roll is redundant: the posture criterion holds it at its posture (0).
campaign:
  gateway_config: ../gateway/compact4.yaml
  seed: 1                    # the simulated arm's noise for this campaign (replaces the gateway file's mujoco.seed;
                             # scripts/seed_sweep varies it); a real arm has none

  arm:
    model: ../arm/compact4.xml   # MJCF; kinematics (FK, IK with posture) from its bodies
    q_start: [0.0, -0.7, -0.5, 0.0]   # [rad] IK start for the path's first point

  path:
    kind: polyline             # a straight 0.16 m line across the front, rest to rest
    duration_s: 1.8
    waypoints: [[0.27, -0.08, 0.48], [0.27, 0.08, 0.48]]

  base_dt_s: 0.0025

  motions:
    - {id: r1, scale: uniform, k: 1.0}
    - {id: r2, scale: uniform, k: 3.0}
    - {id: r3, scale: uniform, k: 1.5}
    - {id: r4, scale: polynomial, coeffs: [0.0, 1.0, 0.2]}

  trial:
    period_s: 0.001
    kp: [60.0, 60.0, 60.0, 15.0]   # [A/rad] stiff for these small drives (yaw ~7 Hz, damping ~1); the roll as paper.yaml
    kd: [3.0, 3.0, 3.0, 0.75]      # [A/(rad/s)] (15 / 0.75 gave ILC 0.25 mm, T_opt / T* 1.23, true peak 9.4 x)
    current_limit_A: [1.2, 1.2, 1.2, 1.2]
    q_min: [-3.0, -1.55, -2.6, -3.0]
    q_max: [3.0, 1.55, 0.15, 3.0]
    qd_max: [6.0, 6.0, 6.0, 6.0]
    saturation: clamp

  learning:
    iterations: 15
    tolerance_mm: 0
    max_retries: 2
    average_last: 5
    dwell_s: 0.3
    ilc:
      phi: [30.0, 30.0, 30.0, 7.5]   # half the feedback gains, as paper.yaml
      gamma: [1.5, 1.5, 1.5, 0.375]
      shift_samples: 3
      q_cutoff_hz: 10
      q_order: 2

  synthesis:                 # as paper.yaml (docs/maths.md 5d, 5e): seed 1 T_opt/T* 1.027 -> 1.002,
                             # the plant's peak current along the plan 1.29 -> 1.07 x the limit
    rest_model: {model_fraction: 0.15, fit_fraction: 0.15, approach_model_fraction: 0.45, approach_fit_fraction: 0.45,
                 rank_tolerance: 0.01, friction_onset: immediate}
    viscous: joint
    feedforward_delay_s: 0.0015  # the gateway's 1-period command delay + half a period of hold
                                 # (polyline.yaml): true peak 1.067 / 1.081 / 1.120 -> 1.054 / 1.069 / 1.104 x, seeds 1-3

  planner:
    current_limit_A: [1.0, 1.0, 1.0, 1.0]
    solver: reachability
    joint_velocity_max: [5.0, 5.0, 5.0, 5.0]
    max_condition: 1.0e6
