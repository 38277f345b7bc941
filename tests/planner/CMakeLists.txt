undertow_add_gtest(planner_test
  SOURCES planner_test.cpp
  LIBS undertow::planner undertow::math
  LABELS unit
  TIMEOUT 120)
