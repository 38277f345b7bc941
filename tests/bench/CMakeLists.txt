# Google Benchmark programs (not run by ctest). Each owner adds their own lines.

# --- math: signature recovery + synthesis (owner: math)
add_executable(bench_signature bench_signature.cpp)
undertow_project_options(bench_signature)
target_link_libraries(bench_signature PRIVATE undertow::math benchmark::benchmark benchmark::benchmark_main)

# --- plant + gateway core: steps/s, fast trial, real-time jitter (owner: plant/gateway)
add_executable(bench_plant bench_plant.cpp)
undertow_project_options(bench_plant)
target_link_libraries(bench_plant PRIVATE undertow::mujoco_backend undertow::plant benchmark::benchmark benchmark::benchmark_main)

# --- planner: reachability vs grid reference, 3 joints (owner: planner)
add_executable(bench_planner bench_planner.cpp)
undertow_project_options(bench_planner)
target_link_libraries(bench_planner PRIVATE undertow::planner undertow::math benchmark::benchmark)  # own main (--figures)

# --- DDS: round trip of the largest trial request/result across processes (owner: services)
if(TARGET undertow::dds_runtime)
  add_executable(bench_dds bench_dds.cpp)
  undertow_project_options(bench_dds)
  target_link_libraries(bench_dds PRIVATE undertow::dds_runtime benchmark::benchmark)
  target_compile_definitions(bench_dds PRIVATE UNDERTOW_QOS_FILE="${PROJECT_SOURCE_DIR}/config/dds/undertow_qos.xml")
endif()

# --- metrics: facade update cost (ns), scrape cost, control-loop jitter with/without scrape (owner: metrics)
if(TARGET undertow::metrics_prometheus)
  add_executable(bench_metrics bench_metrics.cpp)
  undertow_project_options(bench_metrics)
  target_include_directories(bench_metrics PRIVATE ${PROJECT_SOURCE_DIR}/tests/metrics)
  target_link_libraries(bench_metrics PRIVATE undertow::metrics_prometheus benchmark::benchmark)
  if(TARGET undertow::gateway_core)
    target_link_libraries(bench_metrics PRIVATE undertow::mujoco_backend)
    target_compile_definitions(bench_metrics PRIVATE UNDERTOW_BENCH_GATEWAY=1
      UNDERTOW_SOURCE_DIR_DEFAULT="${PROJECT_SOURCE_DIR}")
  endif()
endif()

# --- campaign: 15-iteration learning of motion 1, whole in-process campaign (owner: lead)
add_executable(bench_campaign bench_campaign.cpp)
undertow_project_options(bench_campaign)
target_link_libraries(bench_campaign PRIVATE undertow::in_process_executor undertow::mujoco_autoregister benchmark::benchmark benchmark::benchmark_main)
target_compile_definitions(bench_campaign PRIVATE UNDERTOW_SOURCE_DIR_DEFAULT="${PROJECT_SOURCE_DIR}")

# --- BPL: codec cost, demand-to-state round trip over loopback UDP against the emulator (owner: bpl)
add_executable(bench_bpl bench_bpl.cpp)
undertow_project_options(bench_bpl)
target_link_libraries(bench_bpl PRIVATE undertow::bpl_backend benchmark::benchmark)
target_link_libraries(bench_bpl PRIVATE undertow_test_support)
undertow_test_uses_bpl_emulator(bench_bpl)

# --- persistence: durable write (fsync + rename) and verified read of a learned pattern (owner: persistence)
add_executable(bench_persistence bench_persistence.cpp)
undertow_project_options(bench_persistence)
target_link_libraries(bench_persistence PRIVATE undertow::persistence benchmark::benchmark benchmark::benchmark_main)

# --- operations: a fresh `undertow estop` against a real-time gateway, phase by phase; the loop's
# lateness with joint state during trials on and off (own main, prints figures; owner: services)
if(TARGET undertow_operator AND TARGET undertow_gateway_service)
  add_executable(bench_ops bench_ops.cpp)
  undertow_project_options(bench_ops)
  target_include_directories(bench_ops PRIVATE ${PROJECT_SOURCE_DIR}/tests/services)
  target_link_libraries(bench_ops PRIVATE undertow::dds_runtime undertow_test_support GTest::gtest)
  target_compile_definitions(bench_ops PRIVATE UNDERTOW_SERVICES_BIN_DIR="${PROJECT_BINARY_DIR}/services"
    UNDERTOW_OPERATOR_EXE="$<TARGET_FILE:undertow_operator>")
  add_dependencies(bench_ops undertow_operator undertow_gateway_service)
endif()
