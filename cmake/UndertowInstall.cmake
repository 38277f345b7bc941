# Install rules and the Debian package (CPack DEB).
#
# Layout under the install prefix P (`cmake --install build --prefix P`; the
# package installs into /usr); services/common/include/undertow/dds_runtime/
# install_layout.hpp finds these directories from the running executable:
#   P/bin/                       undertow_launch, undertow (operator CLI), undertow_pipeline, undertow_bpl_emulator
#   P/libexec/undertow/<dir>/    the services, as in the build tree (gateway/undertow_gateway, ...):
#                                the installed launcher's default --bin-dir; operator/undertow_operator:
#                                the CLI's body that bin/undertow runs (services/operator/CMakeLists.txt)
#   P/share/undertow/config/     config/ (arm, campaign, dds, gateway, services, bpl)
#   P/share/undertow/deploy/     local.yaml, vehicle.yaml, topside.yaml (../config/... from there),
#                                tether/ (participant template), security/ (make_pki.sh),
#                                prometheus/, grafana/ (not netns/: the test bench's)
#   P/lib/systemd/system/        undertow@.service and undertow-estop-agent.service, their UNDERTOW_PREFIX set to P
# Config files name each other by paths relative to themselves, so the
# installed tree works from any prefix just as the source tree does.
include(GNUInstallDirs)
set(UNDERTOW_INSTALL_SERVICES_DIR "${CMAKE_INSTALL_LIBEXECDIR}/undertow")
set(UNDERTOW_INSTALL_DATA_DIR "${CMAKE_INSTALL_DATADIR}/undertow")
set(UNDERTOW_INSTALL_UNIT_DIR "lib/systemd/system")
# From bin/ to the services and to the data (compiled into undertow::dds_runtime).
file(RELATIVE_PATH UNDERTOW_INSTALL_SERVICES_REL "/p/${CMAKE_INSTALL_BINDIR}" "/p/${UNDERTOW_INSTALL_SERVICES_DIR}")
file(RELATIVE_PATH UNDERTOW_INSTALL_DATA_REL "/p/${CMAKE_INSTALL_BINDIR}" "/p/${UNDERTOW_INSTALL_DATA_DIR}")
# From libexec/undertow/<dir>/ (the operator CLI's body) to the data.
file(RELATIVE_PATH UNDERTOW_INSTALL_DATA_FROM_SERVICE_REL "/p/${UNDERTOW_INSTALL_SERVICES_DIR}/dir" "/p/${UNDERTOW_INSTALL_DATA_DIR}")

# undertow_install(): the rules, once every target exists (end of the top-level CMakeLists).
function(undertow_install)
  foreach(_tool undertow_pipeline undertow_bpl_emulator)
    if(TARGET ${_tool})
      install(TARGETS ${_tool} RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
    endif()
  endforeach()
  install(DIRECTORY ${PROJECT_SOURCE_DIR}/config/ DESTINATION ${UNDERTOW_INSTALL_DATA_DIR}/config)
  if(NOT UNDERTOW_BUILD_SERVICES)
    return()
  endif()
  install(TARGETS undertow_launch undertow_operator RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
  install(TARGETS undertow_operator_body RUNTIME DESTINATION ${UNDERTOW_INSTALL_SERVICES_DIR}/operator)
  # <target> <directory under libexec/undertow> (the launcher runs <dir>/undertow_<name>)
  set(_services
    undertow_gateway_service gateway  undertow_gateway_bpl_service gateway
    undertow_learning_service learning  undertow_synthesis_service synthesis
    undertow_planner_service planner  undertow_supervisor_service supervisor
    undertow_supervisor_truth supervisor)
  while(_services)
    list(POP_FRONT _services _target _dir)
    install(TARGETS ${_target} RUNTIME DESTINATION ${UNDERTOW_INSTALL_SERVICES_DIR}/${_dir})
  endwhile()
  install(FILES ${PROJECT_SOURCE_DIR}/deploy/local.yaml ${PROJECT_SOURCE_DIR}/deploy/vehicle.yaml
                ${PROJECT_SOURCE_DIR}/deploy/topside.yaml ${PROJECT_SOURCE_DIR}/deploy/README.md
          DESTINATION ${UNDERTOW_INSTALL_DATA_DIR}/deploy)
  foreach(_dir tether security prometheus grafana)
    if(EXISTS ${PROJECT_SOURCE_DIR}/deploy/${_dir})
      install(DIRECTORY ${PROJECT_SOURCE_DIR}/deploy/${_dir} DESTINATION ${UNDERTOW_INSTALL_DATA_DIR}/deploy
              USE_SOURCE_PERMISSIONS)
    endif()
  endforeach()
  # The units with this install's prefix (CMAKE_INSTALL_PREFIX as `cmake --install
  # --prefix` or CPack sets it; DESTDIR honoured).
  foreach(_unit_name undertow@.service undertow-estop-agent.service)
    install(CODE "
      file(READ \"${PROJECT_SOURCE_DIR}/deploy/systemd/${_unit_name}\" _unit)
      string(REGEX REPLACE \"Environment=UNDERTOW_PREFIX=[^\\n]*\" \"Environment=UNDERTOW_PREFIX=\${CMAKE_INSTALL_PREFIX}\" _unit \"\${_unit}\")
      set(_to \"\$ENV{DESTDIR}\${CMAKE_INSTALL_PREFIX}/${UNDERTOW_INSTALL_UNIT_DIR}\")
      message(STATUS \"Installing: \${_to}/${_unit_name}\")
      file(MAKE_DIRECTORY \"\${_to}\")
      file(WRITE \"\${_to}/${_unit_name}\" \"\${_unit}\")
      list(APPEND CMAKE_INSTALL_MANIFEST_FILES \"\${_to}/${_unit_name}\")")
  endforeach()

  # Debian package: `cpack -G DEB` in the build directory -> undertow_<version>_<arch>.deb.
  # Its dependencies are the Debian packages of the shared libraries the
  # binaries link (dpkg-shlibdeps), plus openssl (make_pki.sh) and adduser
  # (postinst creates the system user `undertow` the unit runs as).
  set(CPACK_GENERATOR DEB)
  set(CPACK_PACKAGE_NAME undertow)
  set(CPACK_PACKAGE_VERSION ${PROJECT_VERSION})
  set(CPACK_PACKAGE_CONTACT "undertow maintainers <undertow@localhost>")
  set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "Minimum-time paths for an underwater arm from learned current patterns")
  set(CPACK_PACKAGE_DESCRIPTION "The undertow services (gateway, learning, synthesis, planner, supervisor), their launcher, the operator CLI, configs, deployment profiles and a systemd unit template.")
  # CPACK_SET_DESTDIR: the install code above sees CMAKE_INSTALL_PREFIX = /usr (not the staging directory).
  set(CPACK_SET_DESTDIR ON)
  set(CPACK_INSTALL_PREFIX /usr)
  set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
  set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
  set(CPACK_DEBIAN_PACKAGE_SECTION science)
  set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
  set(CPACK_DEBIAN_PACKAGE_DEPENDS "openssl, adduser")
  set(CPACK_DEBIAN_PACKAGE_CONTROL_EXTRA ${PROJECT_SOURCE_DIR}/deploy/debian/postinst)
  set(CPACK_DEBIAN_PACKAGE_CONTROL_STRICT_PERMISSION ON)
  include(CPack)
endfunction()
