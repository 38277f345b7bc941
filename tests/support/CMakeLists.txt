# undertow_test_support: helpers every test links (test_support.hpp): the
# source tree's paths compiled in (no environment lookups), temp dirs, bitwise
# comparisons. Header-only.
add_library(undertow_test_support INTERFACE)
target_compile_definitions(undertow_test_support INTERFACE UNDERTOW_TEST_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_link_libraries(undertow_test_support INTERFACE Eigen3::Eigen)

# undertow_test_uses_bpl_emulator(<target>): <target> runs the BPL arm emulator
# (bpl_emulator.hpp: BPL_EMULATOR_PATH, built before it).
function(undertow_test_uses_bpl_emulator target)
  add_dependencies(${target} undertow_bpl_emulator)
  target_compile_definitions(${target} PRIVATE BPL_EMULATOR_PATH="$<TARGET_FILE:undertow_bpl_emulator>")
endfunction()
