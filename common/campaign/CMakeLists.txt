# undertow::campaign: learning, signature, plan, execution through any
# TrialExecutor; the journal. Links the gateway core (no MuJoCo).
add_library(undertow_campaign
  src/learning.cpp
  src/campaign.cpp
  src/refinement.cpp
  src/report.cpp
  src/journal.cpp
  src/service_status.cpp
  src/supervisor.cpp
)
add_library(undertow::campaign ALIAS undertow_campaign)
target_include_directories(undertow_campaign PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(undertow_campaign
  PUBLIC undertow::math undertow::planner undertow::gateway_core undertow::persistence undertow::kinematics
  PRIVATE undertow::config)
undertow_project_options(undertow_campaign)

# undertow::in_process_executor: the gateway core in this process as a
# TrialExecutor. The backend is created by name: link the backend you need
# (undertow::mujoco_autoregister, undertow::bpl_autoregister) next to it.
add_library(undertow_in_process_executor
  src/in_process_executor.cpp
)
add_library(undertow::in_process_executor ALIAS undertow_in_process_executor)
target_link_libraries(undertow_in_process_executor
  PUBLIC undertow::campaign undertow::gateway_core
  PRIVATE undertow::config)
undertow_project_options(undertow_in_process_executor)

# undertow::model_truth: the report's model-based truth computed by a helper
# process (model_truth.hpp), so that its caller does not link MuJoCo.
add_library(undertow_model_truth
  src/model_truth.cpp
)
add_library(undertow::model_truth ALIAS undertow_model_truth)
target_include_directories(undertow_model_truth PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(undertow_model_truth
  PUBLIC undertow::math undertow::persistence
  PRIVATE undertow::config)
undertow_project_options(undertow_model_truth)
