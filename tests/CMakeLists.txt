# The tether participant file with the netns test bench's subnet-0 addresses
# (vehicle 10.213.0.1, topside 10.213.0.2): the shipped template
# deploy/tether/tether.xml filled by deploy/tether/fill_addresses.sh, for the
# tests that load it (the test addresses live here, not in deploy/).
set(UNDERTOW_TEST_TETHER_FILE ${PROJECT_BINARY_DIR}/tests/tether_profiles.xml)
execute_process(
  COMMAND bash ${PROJECT_SOURCE_DIR}/deploy/tether/fill_addresses.sh 10.213.0.1 10.213.0.2
  OUTPUT_FILE ${UNDERTOW_TEST_TETHER_FILE} RESULT_VARIABLE _fill_rc)
if(NOT _fill_rc EQUAL 0)
  message(FATAL_ERROR "deploy/tether/fill_addresses.sh failed (${_fill_rc})")
endif()
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS
  ${PROJECT_SOURCE_DIR}/deploy/tether/tether.xml ${PROJECT_SOURCE_DIR}/deploy/tether/fill_addresses.sh)

add_subdirectory(support)
add_subdirectory(config)
add_subdirectory(math)
add_subdirectory(kinematics)
add_subdirectory(planner)
add_subdirectory(plant)
add_subdirectory(gateway)
add_subdirectory(campaign)
add_subdirectory(bpl)
add_subdirectory(persistence)
add_subdirectory(netns)
add_subdirectory(fuzz)
if(UNDERTOW_BUILD_SERVICES)
  add_subdirectory(services)
  add_subdirectory(supervisor)
  add_subdirectory(metrics)
  add_subdirectory(security)
  add_subdirectory(structure)
  add_subdirectory(install)
endif()
if(UNDERTOW_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()

# scripts/progress.py (scripts/demo's progress per stage) on synthetic service logs.
add_test(NAME progress_test COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/scripts/progress_test.sh ${PROJECT_SOURCE_DIR})
set_tests_properties(progress_test PROPERTIES LABELS unit TIMEOUT 30)
