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
