# The install (cmake/UndertowInstall.cmake): `cmake --install` into a temporary
# prefix runs a short campaign from there; `cpack -G DEB` holds the binaries
# and the unit. Needs every installed target built (the default build). Domain 232.
if(TARGET undertow_launch AND TARGET undertow_supervisor_service AND TARGET undertow_gateway_service)
  add_test(NAME install_test
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/install_test.sh ${PROJECT_BINARY_DIR} 232)
  set_tests_properties(install_test PROPERTIES LABELS "dds;integration" TIMEOUT 240)
endif()
