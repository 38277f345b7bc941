undertow_add_gtest(campaign_test SOURCES campaign_test.cpp
  LIBS undertow::campaign undertow::in_process_executor undertow::mujoco_autoregister undertow::plant undertow::config
  LABELS integration TIMEOUT 600)

# Checkpoint/restore of the learner and the campaign journal (MuJoCo trials
# recorded once, then replayed by request digest).
undertow_add_gtest(resume_test SOURCES resume_test.cpp
  LIBS undertow::campaign undertow::in_process_executor undertow::mujoco_autoregister undertow::config
  LABELS integration resume TIMEOUT 300)

# Refinement rounds and the report's current figures, on synthesised signatures
# (hermetic, no plant).
undertow_add_gtest(refinement_test SOURCES refinement_test.cpp
  LIBS undertow::campaign undertow::config)

# The supervisor's decisions on typed service status (hermetic, no DDS).
undertow_add_gtest(supervisor_test SOURCES supervisor_test.cpp
  LIBS undertow::campaign)

# Whole campaigns with refinement rounds on the analytic reference arm
# (in process, ~20 s): the refined optimum against the arm's exact inverse dynamics.
undertow_add_gtest(analytic_refinement_test SOURCES analytic_refinement_test.cpp
  LIBS undertow::campaign undertow::in_process_executor undertow::analytic_autoregister undertow::config
  LABELS integration TIMEOUT 300)
