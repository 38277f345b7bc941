# toppra_compare: toppra's C++ library against ReachabilityPlanner on the
# planner benchmark's problem (README.md here). Built only when the top-level
# configure is given -DUNDERTOW_TOPPRA_DIR=<toppra install prefix> (the prefix
# of `cmake --install` of toppra's cpp/ folder, holding lib/cmake/toppra);
# nothing of toppra is in this repository and CI never builds this.
find_package(toppra CONFIG REQUIRED PATHS "${UNDERTOW_TOPPRA_DIR}" NO_DEFAULT_PATH)
message(STATUS "toppra_compare: toppra ${toppra_VERSION} from ${toppra_DIR}")
add_executable(undertow_toppra_compare main.cpp)
target_link_libraries(undertow_toppra_compare PRIVATE undertow::planner undertow::math toppra::toppra)
undertow_project_options(undertow_toppra_compare)
