undertow_add_gtest(gateway_core_test
  SOURCES gateway_core_test.cpp
  LIBS undertow::gateway_core undertow::mujoco_autoregister undertow::plant undertow::config
  LABELS plant
  TIMEOUT 120)
