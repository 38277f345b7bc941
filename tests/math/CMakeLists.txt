undertow_add_gtest(math_test
  SOURCES
    kinematics_test.cpp
    time_scale_test.cpp
    signature_test.cpp
    ilc_test.cpp
    rest_model_test.cpp
    reference_arm_dynamics_test.cpp
  LIBS undertow::math
  LABELS unit
  TIMEOUT 120)
