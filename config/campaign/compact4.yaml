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
    kp: [60.0, 60.0, 60.0, 15.0]   # [A/rad] stiff for these small drives (yaw ~7 Hz); the roll as paper.yaml
    kd: [2.5, 3.0, 3.0, 0.75]      # [A/(rad/s)] (15 / 0.75 gave ILC 0.25 mm, T_opt / T* 1.23, true peak 9.4 x).
                                   # Yaw 2.5, not 3.0: its PD's answer to the encoder's quantisation and noise
                                   # (FF+FB minus plan 0.068 A rms, +-0.2-0.28 A peaks at 3.0) clamped the FF+FB at
                                   # the 1.2 A drive limit for 0-3 samples per seed with the plan at 1 A; 2.5:
                                   # 0.058 A rms, +0.17 A peak, 0 samples on seeds 1-5. The price: the learned
                                   # signature errs a little on the safe side, T_opt / T* 1.004 against 1.001 with
                                   # 3.0 (2.0: 1.0065; README "Other arms")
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
      q_cutoff_hz: 5                 # as six_joint.yaml; with a yaw kd of 2.0, 10 Hz left the learned f4 rippling
                                     # along the path (noise off, base time 0.45-1.2 s: 0.0055 A rms, 0.014 A peak
                                     # against 0.0018 / 0.0048 at 5 Hz), x ~24 at the plan's switch (a^3 lambda')
      q_order: 2

  synthesis:                 # docs/maths.md 5d-5f; README "Other arms" has the figures and what was tried
    # Rest-model windows (fractions of the 0.9 s from a rest to the middle): departure 0.2 / 0.25,
    # approach 0.3 / 0.3. paper.yaml's approach 0.45 / 0.45 fitted M0 over base time 0.99-1.40 s,
    # far from the rest, where the constant-M0 structure does not hold for the yaw's f3: the
    # model's f3 came out 2-5 % above the plant's from there to the end (the learned f3, noise
    # off, is within 0.0016 A of it up to 1.6 s) and the plan's acceleration-to-braking switch (~1.26 s)
    # sat in the blend. Seeds 1-3 true peak with the 5 Hz Q filter (yaw kd 3.0): 1.050-1.055 (0.15 / 0.15,
    # 0.45 / 0.45) -> 1.023 (approach 0.3 / 0.3) -> 1.007-1.018 (departure 0.2 / 0.25 too).
    rest_model: {model_fraction: 0.2, fit_fraction: 0.25, approach_model_fraction: 0.3, approach_fit_fraction: 0.3,
                 rank_tolerance: 0.01, friction_onset: immediate}
    viscous: joint
    feedforward_delay_s: 0.0015  # the gateway's 1-period command delay + half a period of hold
                                 # (polyline.yaml); 0.002 / 0.0025 moved the true peak by < 1 % (earlier windows)
    # As paper.yaml: a local cubic over +/-0.15 s of base time through the learned f4 (only r4
    # carries it). Seeds 1-5 true peak 1.003-1.006 with it; yaw kd 2.5 without it: 1.007 / 1.025
    # / 1.009 (seeds 1-3); with the earlier windows and gains it alone gave 1.052-1.054.
    f4_smoothing_s: 0.15

  planner:
    current_limit_A: [1.0, 1.0, 1.0, 1.0]
    solver: reachability
    joint_velocity_max: [5.0, 5.0, 5.0, 5.0]
    max_condition: 1.0e6
