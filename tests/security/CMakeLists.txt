# DDS-Security tests, label security. Domains 150..159 (single host),
# 160..169 (namespaces). The fixture security_pki makes the test PKIs with
# openssl (deploy/security/make_pki.sh) in the build tree; nothing is downloaded.
set(UNDERTOW_TEST_PKI ${CMAKE_CURRENT_BINARY_DIR}/pki-root)
add_test(NAME security_pki_test
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/make_test_pki.sh ${PROJECT_SOURCE_DIR} ${UNDERTOW_TEST_PKI})
set_tests_properties(security_pki_test PROPERTIES LABELS security TIMEOUT 120 FIXTURES_SETUP security_pki)

if(TARGET undertow_supervisor_service AND TARGET undertow_gateway_service AND TARGET undertow_operator)
  undertow_add_gtest(security_test
    SOURCES security_test.cpp
    LIBS undertow::dds_runtime
    LABELS "security;dds;integration" TIMEOUT 300)
  target_include_directories(security_test PRIVATE ${PROJECT_SOURCE_DIR}/tests/services)
  target_compile_definitions(security_test PRIVATE
    UNDERTOW_TEST_TETHER_FILE="${UNDERTOW_TEST_TETHER_FILE}"
    UNDERTOW_TEST_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    UNDERTOW_SERVICES_BIN_DIR="${PROJECT_BINARY_DIR}/services"
    UNDERTOW_TEST_PKI="${UNDERTOW_TEST_PKI}"
    UNDERTOW_OPERATOR_EXE="$<TARGET_FILE:undertow_operator>")
  # Two ctest entries from one executable: files and start-up (in-process
  # validation, no secure participant here) and access/campaign (secure
  # participants in this process).
  set_tests_properties(security_test PROPERTIES FIXTURES_REQUIRED security_pki)
  set_property(TEST security_test APPEND PROPERTY ENVIRONMENT "GTEST_FILTER=SecurityConfig.*:SecurityStartup.*")
  add_test(NAME security_access_test
    COMMAND security_test --gtest_color=no --gtest_filter=SecurityAccess.*:SecurityCampaign.*)
  set_tests_properties(security_access_test PROPERTIES LABELS "security;dds;integration" TIMEOUT 300
    FIXTURES_REQUIRED security_pki ENVIRONMENT "UNDERTOW_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
  if(UNDERTOW_SANITIZE)
    # Fast DDS 2.9.1's PKIDH::begin_handshake_reply leaks the remote's parsed
    # certificate when it fails to verify (the participant from another CA);
    # the fast unwinder stops inside libcrypto, so the suppression names it.
    set_property(TEST security_access_test APPEND PROPERTY ENVIRONMENT
      "LSAN_OPTIONS=suppressions=${CMAKE_CURRENT_SOURCE_DIR}/lsan_fastdds_pkidh.supp")
  endif()
  add_dependencies(security_test undertow_operator undertow_launch undertow_gateway_service undertow_learning_service
    undertow_synthesis_service undertow_planner_service undertow_supervisor_service)
endif()

# Encryption on the wire across the two namespaces (root, tshark; else skipped).
add_executable(security_probe security_probe.cpp)
target_link_libraries(security_probe PRIVATE undertow::dds_runtime)
undertow_project_options(security_probe)
add_test(NAME security_encryption_netns_test
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/encryption_netns_test.sh ${PROJECT_SOURCE_DIR}
    $<TARGET_FILE:security_probe> ${UNDERTOW_TEST_PKI}/pki ${PROJECT_SOURCE_DIR}/config/dds/undertow_qos.xml)
set_tests_properties(security_encryption_netns_test PROPERTIES LABELS "security;netns" TIMEOUT 150
  SKIP_RETURN_CODE 77 RUN_SERIAL ON FIXTURES_REQUIRED security_pki)

# The campaign split across the two namespaces, security off and on (root; else skipped).
add_test(NAME security_campaign_netns_test
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/campaign_netns_test.sh ${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR}
    ${UNDERTOW_TEST_PKI}/pki)
set_tests_properties(security_campaign_netns_test PROPERTIES LABELS "security;netns" TIMEOUT 240
  SKIP_RETURN_CODE 77 RUN_SERIAL ON FIXTURES_REQUIRED security_pki)
