undertow_add_gtest(plant_test
  SOURCES plant_test.cpp
  LIBS undertow::plant undertow::config mujoco::mujoco
  LABELS plant
  TIMEOUT 120)
undertow_add_gtest(plant_math_test
  SOURCES plant_math_test.cpp
  LIBS undertow::plant undertow::math
  LABELS plant
  TIMEOUT 120)
undertow_add_gtest(tip_path_check_test
  SOURCES tip_path_check_test.cpp
  LIBS undertow::plant undertow::math undertow::campaign undertow::config
  LABELS plant
  TIMEOUT 60)
