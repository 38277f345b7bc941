# DDS layer tests (label dds). Each test uses its own DDS domain ids:
#   dds_runtime_test 110-129, dds_conversions_test (none), gateway_service_test 130-139,
#   campaign_dds_test 140-149, resume_dds_test 170-179, any_arm_dds_test 228-230, bench_dds 200, refinement_dds_test 210-214,
#   safe_stop_test 220-223 and 104, operator_cli_test 224-225, 103, 105 and 106, ownership_test 226-227, rejection_metrics_test 231, synthesis_service_test 107, arms_dds_test 100-101, stage_timeout_dds_test 102. Shared-memory checks look only at the
#   /dev/shm files the process under test had mapped (tests run in parallel).
# undertow_add_campaign_test(<name> SOURCES ... LIBS ... LABELS ... TIMEOUT s
#                            [DEFINITIONS ...] [DEPENDS ...])
# A test that runs the five services under the launcher: it gets the source
# and services directories as UNDERTOW_TEST_SOURCE_DIR / UNDERTOW_SERVICES_BIN_DIR
# and depends on every service binary. Skipped without the service targets.
function(undertow_add_campaign_test name)
  cmake_parse_arguments(A "" "TIMEOUT" "SOURCES;LIBS;LABELS;DEFINITIONS;DEPENDS" ${ARGN})
  if(NOT (TARGET undertow_supervisor_service AND TARGET undertow_gateway_service))
    return()
  endif()
  undertow_add_gtest(${name} SOURCES ${A_SOURCES} LIBS ${A_LIBS} LABELS ${A_LABELS} TIMEOUT ${A_TIMEOUT})
  target_compile_definitions(${name} PRIVATE
    UNDERTOW_TEST_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    UNDERTOW_SERVICES_BIN_DIR="${PROJECT_BINARY_DIR}/services"
    ${A_DEFINITIONS})
  add_dependencies(${name} undertow_launch undertow_gateway_service undertow_learning_service
    undertow_synthesis_service undertow_planner_service undertow_supervisor_service ${A_DEPENDS})
endfunction()

undertow_add_gtest(dds_runtime_test
  SOURCES dds_runtime_test.cpp
  LIBS undertow::dds_runtime
  LABELS dds TIMEOUT 120)
target_compile_definitions(dds_runtime_test PRIVATE UNDERTOW_TEST_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

if(TARGET undertow::dds_convert)
  undertow_add_gtest(dds_conversions_test
    SOURCES dds_conversions_test.cpp
    LIBS undertow::dds_convert
    LABELS dds unit TIMEOUT 60)
  if(TARGET undertow::gateway_core)
    target_compile_definitions(dds_conversions_test PRIVATE UNDERTOW_HAVE_GATEWAY_CORE=1)
  endif()
  if(TARGET undertow::dds_campaign)
    target_link_libraries(dds_conversions_test PRIVATE undertow::dds_campaign)
    target_compile_definitions(dds_conversions_test PRIVATE UNDERTOW_HAVE_DDS_CAMPAIGN=1)
  endif()
endif()

if(TARGET undertow_gateway_service)
  undertow_add_gtest(gateway_service_test
    SOURCES gateway_service_test.cpp
    LIBS undertow::dds_runtime
    LABELS dds integration TIMEOUT 180)
  target_compile_definitions(gateway_service_test PRIVATE
    UNDERTOW_TEST_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    UNDERTOW_GATEWAY_EXE="$<TARGET_FILE:undertow_gateway_service>")
  add_dependencies(gateway_service_test undertow_gateway_service)
endif()

if(TARGET undertow_synthesis_service)
  undertow_add_gtest(synthesis_service_test
    SOURCES synthesis_service_test.cpp
    LIBS undertow::dds_runtime
    LABELS dds integration TIMEOUT 60)
  target_compile_definitions(synthesis_service_test PRIVATE
    UNDERTOW_TEST_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    UNDERTOW_SYNTHESIS_EXE="$<TARGET_FILE:undertow_synthesis_service>")
  add_dependencies(synthesis_service_test undertow_synthesis_service)
endif()

# Every counted rejection on the gateway's path read from its /metrics page
# (gateway process on BPL against a scripted arm; domain 231).
if(TARGET undertow_gateway_service)
  undertow_add_gtest(rejection_metrics_test
    SOURCES rejection_metrics_test.cpp
    LIBS undertow::dds_runtime undertow::bpl
    LABELS dds integration TIMEOUT 120)
  target_compile_definitions(rejection_metrics_test PRIVATE
    UNDERTOW_TEST_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    UNDERTOW_GATEWAY_EXE="$<TARGET_FILE:undertow_gateway_service>")
  add_dependencies(rejection_metrics_test undertow_gateway_service)
endif()

undertow_add_campaign_test(campaign_dds_test
  SOURCES campaign_dds_test.cpp
  LIBS undertow::dds_runtime undertow::dds_convert undertow::planner undertow::math
  LABELS dds integration TIMEOUT 300)

# Crash and resume (docs/operations.md section 3): kill -9 of each topside service under the
# launcher with a state directory; results identical to an uninterrupted run.
# Domains 170-179.
undertow_add_campaign_test(resume_dds_test
  SOURCES resume_dds_test.cpp
  LIBS undertow::dds_runtime undertow::persistence
  LABELS dds integration resume TIMEOUT 240)

# Broken configuration refused by every service binary and the launcher (exit 2, file and key named).
undertow_add_campaign_test(bad_config_test
  SOURCES bad_config_test.cpp
  LABELS dds TIMEOUT 120)

# Refinement rounds over DDS: identical to the in-process experiment, also
# after a kill -9 of learning or the supervisor mid-round. Domains 210-214.
undertow_add_campaign_test(refinement_dds_test
  SOURCES refinement_dds_test.cpp
  LIBS undertow::dds_runtime
  LABELS dds integration resume TIMEOUT 240
  DEFINITIONS UNDERTOW_PIPELINE_EXE="$<TARGET_FILE:undertow_pipeline>"
  DEPENDS undertow_pipeline)

# A safe stop on every exit path: SIGTERM to the launcher, the supervisor or
# the gateway mid-trial (real-time clock) -> safe hold, exit codes. Domains 220-223.
undertow_add_campaign_test(safe_stop_test
  SOURCES safe_stop_test.cpp
  LIBS undertow::dds_runtime
  LABELS dds integration TIMEOUT 240)

# The operator CLI (`undertow`) and its e-stop agent against real services. Domains 224-225, 103, 105, 106.
if(TARGET undertow_operator)
  undertow_add_campaign_test(operator_cli_test
    SOURCES operator_cli_test.cpp
    LIBS undertow::dds_runtime
    LABELS dds integration TIMEOUT 240
    DEFINITIONS UNDERTOW_OPERATOR_EXE="$<TARGET_FILE:undertow_operator>"
    DEPENDS undertow_operator)
endif()

# Any arm over DDS: the 4- and 6-joint campaigns identical to in process; the
# gateway refuses a plant that is not the campaign's arm. Domains 228-230.
undertow_add_campaign_test(any_arm_dds_test
  SOURCES any_arm_dds_test.cpp
  LIBS undertow::dds_runtime
  LABELS dds integration TIMEOUT 400
  DEFINITIONS UNDERTOW_PIPELINE_EXE="$<TARGET_FILE:undertow_pipeline>"
  DEPENDS undertow_pipeline)

# One campaign per arm: a second supervisor on the domain of a running
# campaign is refused (exit 4) naming it; the first's report is a lone run's. Domains 226-227.
undertow_add_campaign_test(ownership_test
  SOURCES ownership_test.cpp
  LIBS undertow::dds_runtime
  LABELS dds integration TIMEOUT 240)

# Several named arms on one domain: two campaigns on two arms at once, no
# cross-talk, each report identical to a lone run. Domains 100-101.
undertow_add_campaign_test(arms_dds_test
  SOURCES arms_dds_test.cpp
  LIBS undertow::dds_runtime
  LABELS dds integration TIMEOUT 400)

# Stage timeouts: a planner that beats and never answers ends the campaign at
# stage_timeouts.plan_s with the typed reason, the gateway stopped. Domain 102.
undertow_add_campaign_test(stage_timeout_dds_test
  SOURCES stage_timeout_dds_test.cpp
  LIBS undertow::dds_runtime
  LABELS dds integration TIMEOUT 240)
