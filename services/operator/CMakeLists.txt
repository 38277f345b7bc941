# undertow: the operator CLI (status, list, estop, stop, resume, echo) over
# the same DDS settings as the services.
add_library(undertow_operator_core operator_core.cpp)
target_include_directories(undertow_operator_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(undertow_operator_core PUBLIC undertow::dds_runtime undertow::dds_convert)
undertow_project_options(undertow_operator_core)
add_executable(undertow_operator main.cpp)
set_target_properties(undertow_operator PROPERTIES OUTPUT_NAME undertow)
target_link_libraries(undertow_operator PRIVATE undertow_operator_core)
target_compile_definitions(undertow_operator PRIVATE
  UNDERTOW_OPERATOR_CONFIG="${PROJECT_SOURCE_DIR}/config/services/operator.yaml")
undertow_project_options(undertow_operator)
