# undertow::planner — time-optimal speed pattern on the t-lambda plane:
# reachability solver (default) and the paper's grid search (reference).
add_library(undertow_planner
  src/plan_common.cpp
  src/reachability_planner.cpp
  src/grid_reference_planner.cpp
  src/current_limit_table.cpp
  src/rate_limited_nlp.cpp
)
add_library(undertow::planner ALIAS undertow_planner)
target_include_directories(undertow_planner PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(undertow_planner PUBLIC undertow::math Eigen3::Eigen)
# Ipopt (Debian's coinor-libipopt-dev, with MUMPS): the current-rate limit's
# interior point (rate_limited_nlp.cpp); private, its headers stay inside.
find_package(PkgConfig REQUIRED)
pkg_check_modules(IPOPT REQUIRED IMPORTED_TARGET ipopt)
target_link_libraries(undertow_planner PRIVATE PkgConfig::IPOPT)
undertow_project_options(undertow_planner)
# The solver and the validation never read errno: without it std::sqrt is one
# instruction (no negative-argument branch to the library call) and
# vectorises; same results. (current_limit_table.cpp reads strtod's errno.)
set_source_files_properties(src/reachability_planner.cpp src/plan_common.cpp PROPERTIES
  COMPILE_OPTIONS "$<$<CXX_COMPILER_ID:GNU,Clang>:-fno-math-errno>")
