# undertow::planner — time-optimal speed pattern on the t-lambda plane:
# reachability solver (default) and the paper's grid search (reference).
set(UNDERTOW_PLANNER_SOURCES
  src/plan_common.cpp
  src/reachability_planner.cpp
  src/grid_reference_planner.cpp
  src/current_limit_table.cpp
  src/rate_limited_nlp.cpp
)
# Ipopt (Debian's coinor-libipopt-dev, with MUMPS): the current-rate limit's
# interior point (rate_limited_nlp.cpp); private, its headers stay inside.
find_package(PkgConfig REQUIRED)
pkg_check_modules(IPOPT REQUIRED IMPORTED_TARGET ipopt)
# The solver and the validation never read errno: without it std::sqrt is one
# instruction (no negative-argument branch to the library call) and
# vectorises; same results. (current_limit_table.cpp reads strtod's errno.)
set_source_files_properties(src/reachability_planner.cpp src/plan_common.cpp PROPERTIES
  COMPILE_OPTIONS "$<$<CXX_COMPILER_ID:GNU,Clang>:-fno-math-errno>")

function(undertow_planner_library target)
  add_library(${target} ${UNDERTOW_PLANNER_SOURCES})
  target_include_directories(${target} PUBLIC
    $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
  target_link_libraries(${target} PUBLIC undertow::math Eigen3::Eigen)
  target_link_libraries(${target} PRIVATE PkgConfig::IPOPT)
  undertow_project_options(${target})
endfunction()

undertow_planner_library(undertow_planner)
add_library(undertow::planner ALIAS undertow_planner)
# The same sources with the scalar fallbacks of their SSE2 paths
# (src/compiler_support.hpp: what a target without SSE2 builds), for
# tests/planner's planner_scalar_test only.
undertow_planner_library(undertow_planner_scalar)
target_compile_definitions(undertow_planner_scalar PRIVATE UNDERTOW_NO_SIMD)
