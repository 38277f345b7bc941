# Network-namespace tether tests (label netns): need root and `ip netns`;
# skipped (exit 77) otherwise. Bounded in time, clean up after themselves.
if(UNDERTOW_TETHER_AVAILABLE)
  set(_tether $<TARGET_FILE:undertow_tether>)
else()
  set(_tether "")
endif()
add_test(NAME netns_tether_test
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/netns_test.sh ${PROJECT_SOURCE_DIR}/deploy/netns "${_tether}")
set_tests_properties(netns_tether_test PROPERTIES LABELS netns TIMEOUT 120 SKIP_RETURN_CODE 77 RUN_SERIAL ON)

# The tether's Fast DDS profile (deploy/tether/tether.xml with the test
# bench's addresses, UNDERTOW_TEST_TETHER_FILE): loads, and says what the
# tether needs. Links fastrtps here only.
if(TARGET fastrtps)
  undertow_add_gtest(tether_profile_test
    SOURCES tether_profile_test.cpp
    LIBS fastrtps fastcdr
    LABELS unit
    TIMEOUT 60)
  set_property(TEST tether_profile_test APPEND PROPERTY ENVIRONMENT "SKIP_DEFAULT_XML_FILE=1")
  target_compile_definitions(tether_profile_test PRIVATE UNDERTOW_TEST_TETHER_FILE="${UNDERTOW_TEST_TETHER_FILE}")
  # Helper run by netns_test.sh: discovery over the veth with multicast blocked.
  add_executable(tether_discovery_probe tether_discovery_probe.cpp)
  target_link_libraries(tether_discovery_probe PRIVATE fastrtps fastcdr)
  undertow_project_options(tether_discovery_probe)
  set(_probe $<TARGET_FILE:tether_discovery_probe>)
else()
  set(_probe "")
endif()
set_property(TEST netns_tether_test APPEND PROPERTY ENVIRONMENT "UNDERTOW_DISCOVERY_PROBE=${_probe}")

# The campaign split across the namespaces (gateway = vehicle, the rest =
# topside): clean, lossy, tether cuts with the watchdog's safe hold, gateway
# restart. Root only (skip 77 otherwise); each removes its namespaces.
if(TARGET undertow_launch AND TARGET undertow_gateway_service)
  foreach(_scenario split lossy cut gwrestart crash)
    add_test(NAME netns_campaign_${_scenario}_test
      COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tether_campaign_test.sh ${_scenario}
              ${PROJECT_BINARY_DIR}/services ${PROJECT_SOURCE_DIR} "${_tether}")
    set_tests_properties(netns_campaign_${_scenario}_test PROPERTIES
      LABELS "netns;tether" TIMEOUT 600 SKIP_RETURN_CODE 77 RUN_SERIAL ON)
  endforeach()
endif()
