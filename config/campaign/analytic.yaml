# The paper's campaign (paper.yaml) on the analytic reference arm
# (config/gateway/analytic.yaml): no noise, no command delay, the plant's exact
# inverse dynamics known in closed form (the truth of the report). What the
# method itself leaves (README "The analytic reference arm").
extends: paper.yaml
campaign:
  gateway_config: ../gateway/analytic.yaml
  learning:
    ilc:
      q_cutoff_hz: 20        # no noise to filter: 10 Hz gave T_opt / T* 0.997, true peak 1.028 x
  synthesis:
    rest_model:
      friction_onset: immediate   # its Coulomb friction is 0.3 N m (0.05 A): learned onset 1.07 x at the start
