add_library(undertow_config
  src/environment.cpp
  src/node.cpp
)
add_library(undertow::config ALIAS undertow_config)
target_include_directories(undertow_config PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(undertow_config PRIVATE yaml-cpp)
undertow_project_options(undertow_config)
