# The simulator is a leaf (docs/architecture.md section 3): only the programs
# that simulate link MuJoCo. ldd on the built executables; the simulated
# gateway and the pipeline are the control (they must link it).
set(_without undertow_learning_service undertow_synthesis_service undertow_planner_service
  undertow_supervisor_service undertow_launch undertow_gateway_bpl_service)
set(_with undertow_gateway_service undertow_supervisor_truth undertow_pipeline)
set(_args_without "")
foreach(_t IN LISTS _without)
  list(APPEND _args_without $<TARGET_FILE:${_t}>)
endforeach()
set(_args_with "")
foreach(_t IN LISTS _with)
  list(APPEND _args_with $<TARGET_FILE:${_t}>)
endforeach()
add_test(NAME structure_no_mujoco_test COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/no_mujoco_test.sh without ${_args_without})
add_test(NAME structure_mujoco_control_test COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/no_mujoco_test.sh with ${_args_with})
set_tests_properties(structure_no_mujoco_test structure_mujoco_control_test PROPERTIES LABELS unit TIMEOUT 30)

undertow_add_gtest(model_truth_test SOURCES model_truth_test.cpp
  LIBS undertow::model_truth undertow::campaign undertow::plant undertow::config
  LABELS plant TIMEOUT 60)
target_compile_definitions(model_truth_test PRIVATE UNDERTOW_TRUTH_HELPER="$<TARGET_FILE:undertow_supervisor_truth>")
add_dependencies(model_truth_test undertow_supervisor_truth)
