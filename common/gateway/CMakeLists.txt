# undertow::gateway_core: HardwareBackend lifecycle, MuJoCo backend with sensor and
# actuator realism, trial validation and the real-time trial runner. No DDS.
add_library(undertow_gateway_core
  src/abort_signal.cpp
  src/hardware_backend.cpp
  src/link_watchdog.cpp
  src/mujoco_backend.cpp
  src/trial.cpp
  src/trial_runner.cpp
  src/gateway_config.cpp
)
add_library(undertow::gateway_core ALIAS undertow_gateway_core)
target_include_directories(undertow_gateway_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(undertow_gateway_core
  PUBLIC Eigen3::Eigen undertow::plant
  PRIVATE undertow::config)
undertow_project_options(undertow_gateway_core)
