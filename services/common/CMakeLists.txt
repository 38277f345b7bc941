find_package(tinyxml2 REQUIRED)
find_package(OpenSSL REQUIRED)

# undertow::service_log: the services' log lines (log.hpp), no DDS: the
# supervisor's core (services/supervisor) logs through it in tests too.
add_library(undertow_service_log src/log.cpp)
add_library(undertow::service_log ALIAS undertow_service_log)
target_include_directories(undertow_service_log PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
undertow_project_options(undertow_service_log)

add_library(undertow_dds_runtime
  src/runtime.cpp
  src/heartbeat.cpp
  src/service.cpp
  src/security.cpp
  src/install_layout.cpp
)
add_library(undertow::dds_runtime ALIAS undertow_dds_runtime)
target_include_directories(undertow_dds_runtime PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(undertow_dds_runtime PUBLIC undertow::idl undertow::config undertow::service_log fastrtps fastcdr PRIVATE tinyxml2::tinyxml2 OpenSSL::Crypto)
target_compile_definitions(undertow_dds_runtime PRIVATE
  UNDERTOW_INSTALL_SERVICES_REL="${UNDERTOW_INSTALL_SERVICES_REL}" UNDERTOW_INSTALL_DATA_REL="${UNDERTOW_INSTALL_DATA_REL}"
  UNDERTOW_INSTALL_DATA_FROM_SERVICE_REL="${UNDERTOW_INSTALL_DATA_FROM_SERVICE_REL}")
undertow_project_options(undertow_dds_runtime)

# IDL <-> core conversions (needs the cores; parts skipped until they exist).
if(TARGET undertow::planner AND TARGET undertow::math)
  set(_convert_sources src/conversions.cpp)
  set(_convert_libs undertow::idl undertow::math undertow::planner)
  if(TARGET undertow::gateway_core)
    list(APPEND _convert_sources src/conversions_gateway.cpp)
    list(APPEND _convert_libs undertow::gateway_core)
  endif()
  add_library(undertow_dds_convert ${_convert_sources})
  add_library(undertow::dds_convert ALIAS undertow_dds_convert)
  target_include_directories(undertow_dds_convert PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
  target_link_libraries(undertow_dds_convert PUBLIC ${_convert_libs})
  undertow_project_options(undertow_dds_convert)
endif()

# campaign::TrialExecutor over DDS.
if(TARGET undertow::dds_convert AND TARGET undertow::campaign AND TARGET undertow::gateway_core)
  add_library(undertow_dds_campaign src/dds_trial_executor.cpp src/campaign_conversions.cpp)
  add_library(undertow::dds_campaign ALIAS undertow_dds_campaign)
  target_link_libraries(undertow_dds_campaign PUBLIC undertow::dds_runtime undertow::dds_convert undertow::campaign undertow::config)
  undertow_project_options(undertow_dds_campaign)
endif()
