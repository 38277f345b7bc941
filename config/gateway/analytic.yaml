# The gateway on the analytic reference arm (gateway/analytic_backend.hpp): the
# paper's arm of Table I in water by its own forward dynamics, exact sensors,
# no noise and no command delay. The noise-free reference for the method's own
# errors; config/campaign/analytic.yaml runs the paper's campaign on it.
gateway:
  backend: analytic
  clock: fast              # fast (deterministic, as fast as possible) | realtime (wall clock)
  hold_time_s: 0.5         # safe hold after an abort: FF off, PD to the abort position, current limited
  realtime_priority: 0
  lock_memory: false
  analytic:
    current_to_torque_Nm_per_A: [5.85, 5.85, 5.85]   # as config/arm/paper_arm.yaml's motors
    coulomb_smoothing_rad_s: 0.01                    # H tanh(qd / eps), as the MuJoCo plant's
    substeps: 4                                      # RK4 steps per control period
