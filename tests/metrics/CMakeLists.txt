# Metrics: facade unit tests, exposition + promtool, and the real-Prometheus
# dashboard test (label prometheus; starts /usr/bin/prometheus on loopback).
undertow_add_gtest(metrics_facade_test
  SOURCES metrics_facade_test.cpp
  LIBS undertow::metrics
  LABELS unit TIMEOUT 60)

undertow_add_gtest(metrics_exposition_test
  SOURCES metrics_exposition_test.cpp
  LIBS undertow::metrics_prometheus undertow::config
  LABELS unit prometheus TIMEOUT 60)

add_executable(undertow_metrics_sample_exporter sample_exporter.cpp)
undertow_project_options(undertow_metrics_sample_exporter)
target_link_libraries(undertow_metrics_sample_exporter PRIVATE undertow::metrics_prometheus)
target_compile_definitions(metrics_exposition_test PRIVATE UNDERTOW_TEST_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

undertow_add_gtest(prometheus_dashboard_test
  SOURCES prometheus_dashboard_test.cpp
  LIBS undertow::metrics
  LABELS slow prometheus TIMEOUT 90)
target_compile_definitions(prometheus_dashboard_test PRIVATE
  UNDERTOW_TEST_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  UNDERTOW_SAMPLE_EXPORTER="$<TARGET_FILE:undertow_metrics_sample_exporter>")
add_dependencies(prometheus_dashboard_test undertow_metrics_sample_exporter)

if(TARGET undertow::metrics_dds)
  undertow_add_gtest(metrics_dds_test
    SOURCES metrics_dds_test.cpp
    LIBS undertow::metrics_dds
    LABELS unit TIMEOUT 60)
endif()

# The same panel check against the five live services of a campaign run
# through the launcher (with --linger so they stay up to be scraped).
if(TARGET undertow_launch AND TARGET undertow_supervisor_service)
  undertow_add_gtest(prometheus_campaign_test
    SOURCES prometheus_campaign_test.cpp
    LIBS undertow::metrics
    LABELS slow prometheus TIMEOUT 90)
  target_compile_definitions(prometheus_campaign_test PRIVATE
    UNDERTOW_TEST_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    UNDERTOW_LAUNCHER="$<TARGET_FILE:undertow_launch>")
  add_dependencies(prometheus_campaign_test undertow_launch undertow_gateway_service undertow_learning_service
                   undertow_synthesis_service undertow_planner_service undertow_supervisor_service)
  # It and console_browser_test each pick a random block of loopback ports in
  # 20000-32000 and check it is free, but the services bind it seconds later:
  # under ctest -j they could pick overlapping blocks. Never at once.
  set_tests_properties(prometheus_campaign_test PROPERTIES RESOURCE_LOCK loopback_port_block)
endif()

# The console templates (the dashboard without Grafana) in headless chromium
# during and after a short real-time campaign (label browser; DDS domains
# 210..219, free loopback ports; screenshots in the build tree).
if(TARGET undertow_launch AND TARGET undertow_supervisor_service)
  add_test(NAME console_browser_test
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/console_browser_test.sh ${PROJECT_SOURCE_DIR}
            $<TARGET_FILE:undertow_launch> ${CMAKE_CURRENT_BINARY_DIR}/console_browser)
  set_tests_properties(console_browser_test PROPERTIES LABELS "browser;prometheus;dds;integration" TIMEOUT 120
                       RESOURCE_LOCK loopback_port_block)
endif()

if(TARGET undertow::campaign_metrics)
  undertow_add_gtest(campaign_metrics_test
    SOURCES campaign_metrics_test.cpp
    LIBS undertow::campaign_metrics
    LABELS unit TIMEOUT 60)
endif()

if(TARGET undertow::service_metrics)
  undertow_add_gtest(service_metrics_test
    SOURCES service_metrics_test.cpp
    LIBS undertow::service_metrics
    LABELS unit TIMEOUT 60)
endif()

# Per-deployment Prometheus configuration (promtool check config, no target
# twice, the vehicle's tether address) and the alert rules (promtool test rules).
add_test(NAME prometheus_config_test
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/prometheus_config_test.sh ${PROJECT_SOURCE_DIR})
set_tests_properties(prometheus_config_test PROPERTIES LABELS "unit;prometheus" TIMEOUT 60)
add_test(NAME prometheus_alert_rules_test COMMAND promtool test rules alerts_test.yml
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}/deploy/prometheus)
set_tests_properties(prometheus_alert_rules_test PROPERTIES LABELS "unit;prometheus" TIMEOUT 60)
