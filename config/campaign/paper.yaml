# The paper's experiment (section IV): path (16), four basic motions, 15 ILC
# trials each, the minimum-time motion under +/-1.0 A, executed FF+FB and FB-only.
# Units are in the key names. Loaded by undertow::campaign::CampaignSettings.
campaign:
  gateway_config: ../gateway/gateway.yaml   # in-process runs: the gateway core and backend to use
  seed: 1                    # the simulated arm's noise for this campaign (replaces the gateway file's mujoco.seed;
                             # scripts/seed_sweep varies it); a real arm has none
  # arm_name: arm            # the arm it runs on (gateway_service.arm_name; default "arm")

  arm:                       # kinematics for IK and the error (18), read from the arm's own model
    model: ../arm/paper_arm.xml   # MJCF or URDF; lengths and base from its bodies (Table I)
    elbow_up: true           # closed-form IK branch (arm_kinematics.hpp)

  path:
    kind: paper              # paper: (16) | polyline: waypoints with a smooth rest-to-rest timing | pose_line | joint_waypoints (README "Paths")
    duration_s: 1.8          # T1

  base_dt_s: 0.0025          # base grid step (the paper's dt): 721 samples

  motions:                   # basic motions r_i(t) (docs/maths.md section 1)
    - {id: r1, scale: uniform, k: 1.0}          # 1.8 s
    - {id: r2, scale: uniform, k: 3.0}          # 5.4 s
    - {id: r3, scale: uniform, k: 1.5}          # 2.7 s
    - {id: r4, scale: polynomial, coeffs: [0.0, 1.0, 0.2]}   # r = 0 + t + t^2/5, 2.448 s

  trial:                     # what the gateway applies in every trial
    period_s: 0.001          # control period
    kp: [15.0, 15.0, 15.0]   # local PD feedback [A/rad] (joint 2: ~4 Hz closed loop, damping ~0.6)
    kd: [0.75, 0.75, 0.75]      # [A/(rad/s)]
    current_limit_A: [1.2, 1.2, 1.2]   # drive limit; the plan's pattern stays inside planner.current_limit_A
    q_min: [-2.5, -1.5, -2.8]          # [rad] leaving them aborts into a safe hold
    q_max: [2.5, 1.5, 2.8]
    qd_max: [6.0, 6.0, 6.0]            # [rad/s]
    saturation: clamp                  # clamp (and count) | abort

  learning:
    iterations: 15
    tolerance_mm: 0          # 0: always run all iterations
    max_retries: 2
    average_last: 5          # learned pattern = mean of the last 5 taught feedforwards (lowers noise)
    dwell_s: 0.3             # rest at the start/end poses inside each trial (ILC edge effects land there)
    ilc:                     # u_{k+1} = Q[u_k + phi e_k(s+shift) + gamma de_k(s+shift)]
      phi: [7.5, 7.5, 7.5]   # [A/rad] (half the feedback gains: robust with the Q filter)
      gamma: [0.375, 0.375, 0.375] # [A s/rad]
      shift_samples: 3          # forward shift: covers the 1-period command delay and the loop lag
      q_cutoff_hz: 10
      q_order: 2
      # q_segments: rest  # cut the Q filter at the motion's start and end (ilc.hpp): the current's
      #                   # kinks there are learned, not smeared (README "Refinement": measured)

  synthesis:
    # f2..f4 next to the path's rests from its kinematics (f4 = M q1', f3 = M q1'',
    # f2 = B q1' with M, B fitted beyond: math/rest_model.hpp, docs/maths.md 5d):
    # the optimum runs at a -> infinity there, where the learned values are least
    # reliable. Fractions of the way to the middle between two rests (0.9 s here):
    # leaving a rest (model_, fit_fraction) and coming to rest (approach_...), where
    # the learned patterns are wrong over a different reach (math/rest_model.hpp).
    # rank_tolerance: the fit ignores directions the windows hardly excite.
    # Remove the block for the paper's recovery from the patterns alone.
    rest_model: {model_fraction: 0.15, fit_fraction: 0.15, approach_model_fraction: 0.45, approach_fit_fraction: 0.45,
                 rank_tolerance: 0.003}
    # f2 = B q1' with one constant B per joint (joint viscous friction: the plant's
    # only velocity-linear force), fitted over the whole path; per_sample (the
    # paper's) leaves the f2/f3 split to the basic motions (a <= 1), which
    # hardly separate them, and the optimum runs at a ~ 3 (math/signature.hpp).
    viscous: joint
    # f4 = M q1' is smooth between rests, but only r4 carries it (divided by its small
    # lambda'), so the learned f4 rings about the plant's by +/-5-10 % at ~8 Hz of base
    # time. A local cubic over +/-0.15 s of base time averages that out
    # (math/inertia_term_smoothing.hpp; README "The inertia term"). 0 = off.
    f4_smoothing_s: 0.15

  planner:
    current_limit_A: [1.0, 1.0, 1.0]   # the paper's (19): upper limit, > 0 [A]
    # current_min_A: [-1.0, -1.0, -1.0]  # lower limit [A], default -current_limit_A (asymmetric allowed)
    # x_start: [0.0, 1.0e9]             # bounds on x = 1/lambda^2 at the first / last sample (planner.hpp)
    # current_limit_path_csv: limits.csv # per-sample limits along the path, t_s,u_max_0..[,u_min_0..] rows,
    #                                    # linear in t, tighter of these and the above (planner/current_limit_table.hpp)
    solver: reachability               # reachability (default) | grid (the paper's search)
    # subdivision: 6                    # knots of x per base interval: T error / m, cost x m (planner.hpp)
    # A bent x per interval (planner.hpp "Bend correction"): the plan 0.26 -> 0.03 % above the
    # converged optimum at this grid, 1.4x the solve's instructions; T* 0.5100 -> 0.5093 s,
    # T_opt / T* and the true peak within their targets (README, "bend pass"). 0 = the plain hold.
    bend_passes: 1
    # current_rate_max_A_s: 300         # |du/dt| <= R [A/s] on the plan's samples: no bang-bang jumps, T cost (planner.hpp)
    joint_velocity_max: [5.0, 5.0, 5.0]  # [rad/s] below the trial abort limit qd_max
    max_condition: 1.0e6

  # refinement: learn slowed copies of the plan where the optimum runs, correct
  # the signature along the plan, re-plan (common/campaign/.../refinement.hpp).
  # Absent = the paper's method (today's default: see README "Refinement" for
  # what it measured on this plant and why it is not on by default yet). Keys:
  # refinement:
  #   slowdowns: [[2.0, 1.6], [1.3, 1.12], [1.05, 1.0]]  # per round: copies r_c = c r_opt (c >= 1)
  #   time_tolerance: 1.0e-3   # stop once T changes by less than 0.1 %
  #   iterations: 6            # ILC trials per copy, u_0 = the current the signature synthesises
  #   average_last: 3
  #   q_cutoff_hz: 0           # Q filter of the copies' ILC; 0 = learning.ilc.q_cutoff_hz
  #   max_rms_mm: 2.0          # a copy tracked worse was not followed: the round is rolled back
  #   max_rms_ratio: 0.8       # a copy whose last trial tracked worse than 0.8 x its first did not
  #                            #   learn (u_0 already at the noise floor): the round is rolled back
  #   trust_region: 1.05       # a re-plan is at most 5 % faster than the plan at any sample
  #   correction: f3           # f3: delta_f2/delta_f3 along the plan's ray | static: one copy at c = 1
  #                            #   per round ([[1.0], [1.0]]), its current error added to f1
  #                            #   (config/campaign/analytic_refined.yaml, docs/maths.md 5c)
  #   q_filter: pattern        # pattern: Q[u_k + ...] | correction: u_0 + Q[u_k - u_0 + ...] (keeps u_0's steps)
  #   copy_edges_s: [0.001, 0.002]  # static: the copy's first / last seconds not used
  #   switch_guard_periods: 4  # static: periods around a switch of the prediction interpolated
  #   switch_jump_A: 0.05      # static: a jump of the prediction above this in one period is a switch
