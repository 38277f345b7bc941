# undertow::metrics_prometheus: Prometheus exposition (prometheus-cpp pull
# exposer) of an undertow::metrics::AtomicRegistry, plus process metrics.
# prometheus-cpp is linked PRIVATE: nothing of it leaks into the interface.
add_library(undertow_metrics_prometheus
  src/exporter.cpp
)
add_library(undertow::metrics_prometheus ALIAS undertow_metrics_prometheus)
target_include_directories(undertow_metrics_prometheus PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(undertow_metrics_prometheus
  PUBLIC undertow::metrics undertow::config
  PRIVATE prometheus-cpp::core prometheus-cpp::pull)
undertow_project_options(undertow_metrics_prometheus)

# undertow::metrics_dds: the DDS runtime's per-topic counters as catalog metrics.
if(TARGET undertow::dds_runtime)
  add_library(undertow_metrics_dds src/dds_counters.cpp)
  add_library(undertow::metrics_dds ALIAS undertow_metrics_dds)
  target_include_directories(undertow_metrics_dds PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
  target_link_libraries(undertow_metrics_dds PUBLIC undertow::metrics undertow::dds_runtime)
  undertow_project_options(undertow_metrics_dds)
endif()

# undertow::service_metrics: what every service does for its metrics (registry
# with service label, DDS counters, exporter from the YAML `metrics:` map with
# env overrides, state gauges).
if(TARGET undertow::metrics_dds)
  add_library(undertow_service_metrics src/service_metrics.cpp)
  add_library(undertow::service_metrics ALIAS undertow_service_metrics)
  target_include_directories(undertow_service_metrics PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
  target_link_libraries(undertow_service_metrics PUBLIC undertow::metrics_prometheus undertow::metrics_dds undertow::dds_runtime)
  undertow_project_options(undertow_service_metrics)
endif()

# undertow::campaign_metrics: a finished campaign's report as the catalog's
# undertow_supervisor_campaign_* gauges (plain C++: metrics facade + campaign core).
if(TARGET undertow::campaign)
  add_library(undertow_campaign_metrics src/campaign_metrics.cpp)
  add_library(undertow::campaign_metrics ALIAS undertow_campaign_metrics)
  target_include_directories(undertow_campaign_metrics PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
  target_link_libraries(undertow_campaign_metrics PUBLIC undertow::metrics undertow::campaign)
  undertow_project_options(undertow_campaign_metrics)
endif()
