# DDS layer tests (label dds). Each test uses its own DDS domain ids:
#   test_dds_runtime 110-129, test_dds_conversions (none), test_gateway_service 130-139,
#   test_campaign_dds 140-149, test_resume_dds 170-179, test_any_arm_dds 228-230, bench_dds 200, test_refinement_dds 210-214,
#   test_safe_stop 220-223, test_operator_cli 224-225, test_ownership 226-227, test_rejection_metrics 231. Shared-memory checks look only at the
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

undertow_add_gtest(test_dds_runtime
  SOURCES test_dds_runtime.cpp
  LIBS undertow::dds_runtime
  LABELS dds TIMEOUT 120)
target_compile_definitions(test_dds_runtime PRIVATE UNDERTOW_TEST_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

if(TARGET undertow::dds_convert)
  undertow_add_gtest(test_dds_conversions
    SOURCES test_dds_conversions.cpp
    LIBS undertow::dds_convert
    LABELS dds unit TIMEOUT 60)
  if(TARGET undertow::gateway_core)
    target_compile_definitions(test_dds_conversions PRIVATE UNDERTOW_HAVE_GATEWAY_CORE=1)
  endif()
  if(TARGET undertow::dds_campaign)
    target_link_libraries(test_dds_conversions PRIVATE undertow::dds_campaign)
    target_compile_definitions(test_dds_conversions PRIVATE UNDERTOW_HAVE_DDS_CAMPAIGN=1)
  endif()
endif()

if(TARGET undertow_gateway_service)
  undertow_add_gtest(test_gateway_service
    SOURCES test_gateway_service.cpp
    LIBS undertow::dds_runtime
    LABELS dds integration TIMEOUT 180)
  target_compile_definitions(test_gateway_service PRIVATE
    UNDERTOW_TEST_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    UNDERTOW_GATEWAY_EXE="$<TARGET_FILE:undertow_gateway_service>")
  add_dependencies(test_gateway_service undertow_gateway_service)
endif()

# Every counted rejection on the gateway's path read from its /metrics page
# (gateway process on BPL against a scripted arm; domain 231).
if(TARGET undertow_gateway_service)
  undertow_add_gtest(test_rejection_metrics
    SOURCES test_rejection_metrics.cpp
    LIBS undertow::dds_runtime undertow::bpl
    LABELS dds integration TIMEOUT 120)
  target_compile_definitions(test_rejection_metrics PRIVATE
    UNDERTOW_TEST_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    UNDERTOW_GATEWAY_EXE="$<TARGET_FILE:undertow_gateway_service>")
  add_dependencies(test_rejection_metrics undertow_gateway_service)
endif()

undertow_add_campaign_test(test_campaign_dds
  SOURCES test_campaign_dds.cpp
  LIBS undertow::dds_runtime
  LABELS dds integration TIMEOUT 300)

# Crash and resume (docs/operations.md section 3): kill -9 of each topside service under the
# launcher with a state directory; results identical to an uninterrupted run.
# Domains 170-179.
undertow_add_campaign_test(test_resume_dds
  SOURCES test_resume_dds.cpp
  LIBS undertow::dds_runtime undertow::persistence
  LABELS dds integration resume TIMEOUT 240)

# Broken configuration refused by every service binary and the launcher (exit 2, file and key named).
undertow_add_campaign_test(test_bad_config
  SOURCES test_bad_config.cpp
  LABELS dds TIMEOUT 120)

# Refinement rounds over DDS: identical to the in-process experiment, also
# after a kill -9 of learning or the supervisor mid-round. Domains 210-214.
undertow_add_campaign_test(test_refinement_dds
  SOURCES test_refinement_dds.cpp
  LIBS undertow::dds_runtime
  LABELS dds integration resume TIMEOUT 240
  DEFINITIONS UNDERTOW_PIPELINE_EXE="$<TARGET_FILE:undertow_pipeline>"
  DEPENDS undertow_pipeline)

# A safe stop on every exit path: SIGTERM to the launcher, the supervisor or
# the gateway mid-trial (real-time clock) -> safe hold, exit codes. Domains 220-223.
undertow_add_campaign_test(test_safe_stop
  SOURCES test_safe_stop.cpp
  LIBS undertow::dds_runtime
  LABELS dds integration TIMEOUT 240)

# The operator CLI (`undertow`) against real services. Domains 224-225.
if(TARGET undertow_operator)
  undertow_add_campaign_test(test_operator_cli
    SOURCES test_operator_cli.cpp
    LIBS undertow::dds_runtime
    LABELS dds integration TIMEOUT 240
    DEFINITIONS UNDERTOW_OPERATOR_EXE="$<TARGET_FILE:undertow_operator>"
    DEPENDS undertow_operator)
endif()

# Any arm over DDS: the 4- and 6-joint campaigns identical to in process; the
# gateway refuses a plant that is not the campaign's arm. Domains 228-230.
undertow_add_campaign_test(test_any_arm_dds
  SOURCES test_any_arm_dds.cpp
  LIBS undertow::dds_runtime
  LABELS dds integration TIMEOUT 400
  DEFINITIONS UNDERTOW_PIPELINE_EXE="$<TARGET_FILE:undertow_pipeline>"
  DEPENDS undertow_pipeline)

# One campaign per arm: a second supervisor on the domain of a running
# campaign is refused (exit 4) naming it; the first's report is a lone run's. Domains 226-227.
undertow_add_campaign_test(test_ownership
  SOURCES test_ownership.cpp
  LIBS undertow::dds_runtime
  LABELS dds integration TIMEOUT 240)
