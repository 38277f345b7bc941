# KDL (orocos-kdl) is the independent reference for the URDF chains; only this test links it.
find_package(orocos_kdl REQUIRED)
undertow_add_gtest(kinematics_test
  SOURCES kinematics_test.cpp
  LIBS undertow::kinematics undertow::math urdfdom::urdfdom_model ${orocos_kdl_LIBRARIES}
  LABELS unit
  TIMEOUT 60)
target_include_directories(kinematics_test SYSTEM PRIVATE ${orocos_kdl_INCLUDE_DIRS})
