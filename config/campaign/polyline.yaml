# The paper's experiment on a polyline path with an interior stop (the arm
# comes to rest at the middle waypoint: PolylinePath, cartesian_path.hpp), in
# the paper arm's workspace around path (16). Everything else as paper.yaml.
extends: paper.yaml
campaign:
  path:
    kind: polyline
    duration_s: 1.8
    waypoints:
      - [0.35, -0.25, 0.75]
      - [0.42, 0.0, 0.68]
      - [0.35, 0.25, 0.75]
  # A fifth basic motion that slows down along the path (r' from 1.6 to 1.24):
  # with r4 (r' from 1 to 1.72) it pins f4, which only the
  # motions with lambda' != 0 carry (15 more trials, 77 in all).
  motions:
    - {id: r1, scale: uniform, k: 1.0}
    - {id: r2, scale: uniform, k: 3.0}
    - {id: r3, scale: uniform, k: 1.5}
    - {id: r4, scale: polynomial, coeffs: [0.0, 1.0, 0.2]}
    - {id: r5, scale: polynomial, coeffs: [0.0, 1.6, -0.1]}
  synthesis:
    # The simulated arm applies a current command one period after it is written
    # (gateway mujoco.command_delay_periods: 1) and holds it for the next period:
    # the learned feedforwards lead the current the motion needs by ~1.5 ms, an
    # error the optimum's speed amplifies (~a^3). Referred back before the
    # recovery; the optimum is commanded 1.5 ms early (math/signature.hpp
    # delayedPattern). Measured in README ("Feedforward delay").
    feedforward_delay_s: 0.0015
  planner:
    # The plain first-order hold here (paper.yaml bends): with one bend pass T* 0.6216 ->
    # 0.6199 s but joint 1's true peak 1.013-1.016 -> 1.014-1.019 x the limit on seeds
    # 1-5 (target 1.02; README "bend pass").
    bend_passes: 0
