undertow_add_gtest(planner_test
  SOURCES planner_test.cpp
  LIBS undertow::planner undertow::math
  LABELS unit
  TIMEOUT 120)
# The same tests on the planner's scalar fallbacks (undertow_planner_scalar):
# the code an ARM vehicle computer runs.
undertow_add_gtest(planner_scalar_test
  SOURCES planner_test.cpp
  LIBS undertow_planner_scalar undertow::math
  LABELS unit
  TIMEOUT 120)
