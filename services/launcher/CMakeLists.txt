add_executable(undertow_launch launcher.cpp)
target_link_libraries(undertow_launch PRIVATE undertow::dds_runtime undertow::config yaml-cpp)
target_compile_definitions(undertow_launch PRIVATE UNDERTOW_SERVICES_BIN_DIR="${PROJECT_BINARY_DIR}/services")
undertow_project_options(undertow_launch)
