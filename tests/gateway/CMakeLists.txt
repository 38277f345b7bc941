undertow_add_gtest(gateway_core_test
  SOURCES gateway_core_test.cpp
  LIBS undertow::gateway_core undertow::mujoco_autoregister undertow::plant undertow::config
  LABELS plant
  TIMEOUT 120)

# One campaign at a time: the gateway's claim with a lease (arm_claim.hpp), on explicit times.
undertow_add_gtest(arm_claim_test
  SOURCES arm_claim_test.cpp
  LIBS undertow::gateway_core
  LABELS unit
  TIMEOUT 30)

# The analytic reference arm's backend (analytic_backend.hpp) against its own inverse dynamics.
undertow_add_gtest(analytic_backend_test
  SOURCES analytic_backend_test.cpp
  LIBS undertow::analytic_autoregister undertow::gateway_core undertow::math undertow::config
  LABELS unit
  TIMEOUT 60)
