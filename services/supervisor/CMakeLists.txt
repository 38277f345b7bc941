if(TARGET undertow::dds_campaign)
  add_executable(undertow_supervisor_service supervisor_service.cpp)
  set_target_properties(undertow_supervisor_service PROPERTIES OUTPUT_NAME undertow_supervisor)
  target_link_libraries(undertow_supervisor_service PRIVATE undertow::dds_campaign undertow::model_truth undertow::service_metrics undertow::campaign_metrics)
  undertow_project_options(undertow_supervisor_service)
  # The report's model-based truth (T*) in its own process, next to the
  # supervisor: the only program of the topside that links MuJoCo.
  add_executable(undertow_supervisor_truth truth_main.cpp)
  target_link_libraries(undertow_supervisor_truth PRIVATE undertow::model_truth undertow::plant)
  undertow_project_options(undertow_supervisor_truth)
  add_dependencies(undertow_supervisor_service undertow_supervisor_truth)
endif()
