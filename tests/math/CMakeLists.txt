undertow_add_gtest(math_tests
  SOURCES
    test_kinematics.cpp
    test_time_scale.cpp
    test_signature.cpp
    test_ilc.cpp
    test_rest_model.cpp
    test_reference_arm_dynamics.cpp
  LIBS undertow::math
  LABELS unit
  TIMEOUT 120)
