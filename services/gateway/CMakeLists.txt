if(TARGET undertow::gateway_core)
  add_library(undertow_gateway_adapter gateway_service.cpp)
  target_include_directories(undertow_gateway_adapter PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(undertow_gateway_adapter PUBLIC undertow::dds_runtime undertow::dds_convert undertow::gateway_core undertow::service_metrics undertow::math undertow::kinematics undertow::dds_campaign)
  undertow_project_options(undertow_gateway_adapter)
  add_executable(undertow_gateway_service main.cpp)
  set_target_properties(undertow_gateway_service PROPERTIES OUTPUT_NAME undertow_gateway)
  # backend: mujoco (the simulated arm) or bpl (a Reach arm, common/bpl) in the gateway YAML
  target_link_libraries(undertow_gateway_service PRIVATE undertow_gateway_adapter
    undertow::mujoco_autoregister undertow::analytic_autoregister undertow::bpl_autoregister)
  undertow_project_options(undertow_gateway_service)
  # The vehicle's gateway for a real arm: the BPL backend only, no MuJoCo
  # (tests/structure checks it with ldd).
  add_executable(undertow_gateway_bpl_service main.cpp)
  set_target_properties(undertow_gateway_bpl_service PROPERTIES OUTPUT_NAME undertow_gateway_bpl)
  target_link_libraries(undertow_gateway_bpl_service PRIVATE undertow_gateway_adapter undertow::bpl_autoregister)
  undertow_project_options(undertow_gateway_bpl_service)
endif()
