# Three targets, so that only a gateway that simulates links MuJoCo
# (docs/architecture.md section 3):
#   undertow::trial           trial request/result types, validation, the one
#                             content digest (noise seed and journal key). Eigen only.
#   undertow::gateway_core    HardwareBackend interface and factory, trial runner,
#                             abort signal, link watchdog, arm claim, gateway config. No MuJoCo.
#   undertow::mujoco_backend  the simulated backend (undertow::plant, MuJoCo);
#   undertow::mujoco_autoregister  link it to register kind "mujoco" (an OBJECT
#                             library, so the linker cannot drop the registration).
add_library(undertow_trial
  src/trial.cpp
)
add_library(undertow::trial ALIAS undertow_trial)
target_include_directories(undertow_trial PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(undertow_trial PUBLIC Eigen3::Eigen)
undertow_project_options(undertow_trial)

add_library(undertow_gateway_core
  src/abort_signal.cpp
  src/arm_claim.cpp
  src/hardware_backend.cpp
  src/link_watchdog.cpp
  src/trial_runner.cpp
  src/gateway_config.cpp
)
add_library(undertow::gateway_core ALIAS undertow_gateway_core)
target_include_directories(undertow_gateway_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(undertow_gateway_core
  PUBLIC Eigen3::Eigen undertow::trial
  PRIVATE undertow::config)
undertow_project_options(undertow_gateway_core)

add_library(undertow_mujoco_backend
  src/mujoco_backend.cpp
)
add_library(undertow::mujoco_backend ALIAS undertow_mujoco_backend)
target_link_libraries(undertow_mujoco_backend
  PUBLIC undertow::gateway_core undertow::plant
  PRIVATE undertow::config)
undertow_project_options(undertow_mujoco_backend)

add_library(undertow_mujoco_autoregister OBJECT src/mujoco_autoregister.cpp)
add_library(undertow::mujoco_autoregister ALIAS undertow_mujoco_autoregister)
target_link_libraries(undertow_mujoco_autoregister PUBLIC undertow::mujoco_backend)
undertow_project_options(undertow_mujoco_autoregister)

# The analytic reference arm (math/reference_arm_dynamics.hpp) by its own forward
# dynamics: a noise-free simulated backend without MuJoCo.
add_library(undertow_analytic_backend
  src/analytic_backend.cpp
)
add_library(undertow::analytic_backend ALIAS undertow_analytic_backend)
target_link_libraries(undertow_analytic_backend
  PUBLIC undertow::gateway_core undertow::math
  PRIVATE undertow::config)
undertow_project_options(undertow_analytic_backend)

add_library(undertow_analytic_autoregister OBJECT src/analytic_autoregister.cpp)
add_library(undertow::analytic_autoregister ALIAS undertow_analytic_autoregister)
target_link_libraries(undertow_analytic_autoregister PUBLIC undertow::analytic_backend)
undertow_project_options(undertow_analytic_autoregister)
