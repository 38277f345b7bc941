# paper.yaml with a current-rate limit of 100 A/s on the minimum-time plan
# (planner.hpp, current_rate_max): the plan's sample currents change by at
# most 100 A/s in the motion's own time, so u_opt has no bang-bang jumps.
# Measured in process on the MuJoCo arm (README, "current-rate limit"): T_opt
# +1.1 % against the plan without the rate (0.5152 against 0.5096 s). The rate
# limit plans without bends.
extends: paper.yaml
campaign:
  planner:
    bend_passes: 0
    current_rate_max_A_s: 100
