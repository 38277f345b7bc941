# undertow::plant: MuJoCo underwater arm (buoyancy, added inertia, smooth Coulomb
# friction, current input) and its ground-truth inverse dynamics.
add_library(undertow_plant
  src/underwater_arm_plant.cpp
  src/ground_truth.cpp
  src/tip_path_check.cpp
)
add_library(undertow::plant ALIAS undertow_plant)
target_include_directories(undertow_plant PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(undertow_plant
  PUBLIC Eigen3::Eigen
  PRIVATE undertow::config mujoco::mujoco)
# DynamicsSignature is a header-only type of common/math.
if(TARGET undertow_math)
  target_link_libraries(undertow_plant PUBLIC undertow::math)
else()
  target_include_directories(undertow_plant PUBLIC ${PROJECT_SOURCE_DIR}/common/math/include)
endif()
undertow_project_options(undertow_plant)
