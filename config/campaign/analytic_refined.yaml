# analytic.yaml (the paper's campaign on the analytic reference arm: no noise,
# no command delay) with refinement rounds (README "Refinement"): each round
# learns the plan itself (one copy at c = 1) from the current the signature
# synthesises for it, adds the copy's current error to f1 (a static
# correction) and re-plans, until T changes by less than 0.1 %.
extends: analytic.yaml
campaign:
  refinement:
    slowdowns: [[1.0], [1.0]]    # two rounds at most: 40 extra trials (with iterations 20)
    correction: static           # the copy's error e enters f1 (refinement.hpp, step 3')
    q_filter: correction         # the copies' Q filter acts on the correction of u_0 only
    q_cutoff_hz: 250             # no noise to filter; the plan's rest ends pass in ~10 ms
    iterations: 20
    average_last: 5
    copy_edges_s: [0.002, 0.002] # the copy's first / last 2 ms, where its ILC does not settle on the step of the current
    switch_guard_periods: 4      # +/- 4 ms around the plan's bang-bang switches
    switch_jump_A: 0.05
    time_tolerance: 1.0e-3
    trust_region: 1.05
