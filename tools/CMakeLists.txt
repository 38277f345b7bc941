add_executable(undertow_pipeline
  pipeline/main.cpp
  pipeline/analytic_demo.cpp
  pipeline/experiment.cpp
  pipeline/check_arm.cpp
)
target_link_libraries(undertow_pipeline PRIVATE
  undertow::campaign undertow::in_process_executor undertow::plant undertow::planner undertow::math undertow::config
  undertow::mujoco_autoregister  # gateway.backend: mujoco (the simulated arm)
  undertow::analytic_autoregister  # gateway.backend: analytic (the noise-free reference arm)
  undertow::bpl_autoregister)  # gateway.backend: bpl (a real Reach arm or the emulator)
undertow_project_options(undertow_pipeline)

# --- BPL arm emulator (owner: bpl)
add_executable(undertow_bpl_emulator bpl_emulator/main.cpp)
target_link_libraries(undertow_bpl_emulator PRIVATE undertow::bpl undertow::mujoco_backend undertow::config)
undertow_project_options(undertow_bpl_emulator)

# --- undertow_tether NFQUEUE loss/delay tool (owner: tether/netns)
add_subdirectory(tether)

# --- toppra comparison harness (owner: planner): only with -DUNDERTOW_TOPPRA_DIR=<toppra install prefix>
if(UNDERTOW_TOPPRA_DIR)
  add_subdirectory(toppra_compare)
endif()
