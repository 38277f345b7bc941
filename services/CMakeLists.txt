# The DDS services: each a small adapter + main over the cores.
#   common/   undertow::dds_runtime (participant, QoS, typed endpoints, heartbeat,
#             service frame) and undertow::dds_convert (IDL <-> core types)
#   gateway/ learning/ synthesis/ planner/ supervisor/   one executable each
#   launcher/ starts the services of a deployment profile (deploy/*.yaml)
#   operator/ `undertow`, the operator CLI (status, estop, stop, resume, echo)
add_subdirectory(common)
add_subdirectory(metrics)
foreach(_svc gateway synthesis planner learning supervisor launcher operator)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${_svc}/CMakeLists.txt)
    add_subdirectory(${_svc})
  endif()
endforeach()
