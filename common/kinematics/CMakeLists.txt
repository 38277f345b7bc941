# undertow::kinematics - serial chains of revolute joints read from the arm's own
# model file (MJCF via tinyxml2, URDF via urdfdom), FK, Jacobian, DLS IK with a
# null-space posture term and joint limits, paths. Eigen only: no MuJoCo, no DDS.
find_package(PkgConfig REQUIRED)
pkg_check_modules(TINYXML2 REQUIRED IMPORTED_TARGET tinyxml2)
add_library(undertow_kinematics
  src/serial_chain.cpp
  src/model_file.cpp
  src/inverse_kinematics.cpp
  src/chain_paths.cpp
  src/yaw_pitch_pitch.cpp
  src/arm.cpp
)
add_library(undertow::kinematics ALIAS undertow_kinematics)
target_include_directories(undertow_kinematics PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(undertow_kinematics
  PUBLIC Eigen3::Eigen undertow::math
  PRIVATE PkgConfig::TINYXML2 urdfdom::urdfdom_model)
undertow_project_options(undertow_kinematics)
