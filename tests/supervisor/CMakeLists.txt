# The supervisor's state machine in process against fakes (hermetic, no DDS).
undertow_add_gtest(supervisor_core_test SOURCES supervisor_core_test.cpp
  LIBS undertow::supervisor_core)
