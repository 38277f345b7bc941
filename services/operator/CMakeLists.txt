# undertow: the operator CLI (status, list, estop, stop, resume, echo) over
# the same DDS settings as the services. Two executables: the entry
# `undertow` (front.cpp: static, no DDS; raises an e-stop's priority before
# anything heavy is loaded, estop_priority.hpp) and the body `undertow_operator`
# (main.cpp) that it runs, beside it in the build tree and in
# libexec/undertow/operator when installed (cmake/UndertowInstall.cmake).
add_library(undertow_operator_core operator_core.cpp estop_priority.cpp)
target_include_directories(undertow_operator_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(undertow_operator_core PUBLIC undertow::dds_runtime undertow::dds_convert)
undertow_project_options(undertow_operator_core)
add_executable(undertow_operator_body main.cpp)
set_target_properties(undertow_operator_body PROPERTIES OUTPUT_NAME undertow_operator)
target_link_libraries(undertow_operator_body PRIVATE undertow_operator_core)
target_compile_definitions(undertow_operator_body PRIVATE
  UNDERTOW_OPERATOR_CONFIG="${PROJECT_SOURCE_DIR}/config/services/operator.yaml")
undertow_project_options(undertow_operator_body)

# The entry: its own copy of estop_priority.cpp, linked statically (no
# sanitizers: nothing of it is shared with the instrumented objects).
add_executable(undertow_operator front.cpp estop_priority.cpp)
set_target_properties(undertow_operator PROPERTIES OUTPUT_NAME undertow)
target_link_libraries(undertow_operator PRIVATE undertow_warnings)
target_link_options(undertow_operator PRIVATE -static)
target_compile_definitions(undertow_operator PRIVATE UNDERTOW_OPERATOR_BODY="undertow_operator"
  UNDERTOW_INSTALL_SERVICES_REL="${UNDERTOW_INSTALL_SERVICES_REL}")
add_dependencies(undertow_operator undertow_operator_body)
