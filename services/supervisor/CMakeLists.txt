# undertow::supervisor_core: the campaign's state machine over ports, no DDS
# (supervisor_core.hpp); tested in process against fakes.
add_library(undertow_supervisor_core supervisor_core.cpp)
add_library(undertow::supervisor_core ALIAS undertow_supervisor_core)
target_include_directories(undertow_supervisor_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(undertow_supervisor_core
  PUBLIC undertow::campaign undertow::config undertow::service_log
  PRIVATE undertow::model_truth undertow::persistence)
undertow_project_options(undertow_supervisor_core)

if(TARGET undertow::dds_campaign)
  add_executable(undertow_supervisor_service supervisor_service.cpp)
  set_target_properties(undertow_supervisor_service PROPERTIES OUTPUT_NAME undertow_supervisor)
  target_link_libraries(undertow_supervisor_service PRIVATE undertow::supervisor_core undertow::dds_campaign undertow::service_metrics undertow::campaign_metrics)
  undertow_project_options(undertow_supervisor_service)
  # The report's model-based truth (T*) in its own process, next to the
  # supervisor: the only program of the topside that links MuJoCo.
  add_executable(undertow_supervisor_truth truth_main.cpp)
  target_link_libraries(undertow_supervisor_truth PRIVATE undertow::model_truth undertow::plant)
  undertow_project_options(undertow_supervisor_truth)
  add_dependencies(undertow_supervisor_service undertow_supervisor_truth)
endif()
