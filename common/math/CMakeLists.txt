# undertow::math — path, IK, time scales, resampling, ILC law, signature and
# synthesis, analytic reference plant. Eigen only.
add_library(undertow_math
  src/arm_kinematics.cpp
  src/cartesian_path.cpp
  src/time_scale.cpp
  src/resampling.cpp
  src/ilc.cpp
  src/signature.cpp
  src/rest_model.cpp
  src/inertia_term_smoothing.cpp
  src/reference_arm_dynamics.cpp
)
add_library(undertow::math ALIAS undertow_math)
target_include_directories(undertow_math PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(undertow_math PUBLIC Eigen3::Eigen)
undertow_project_options(undertow_math)
