undertow_add_gtest(persistence_test
  SOURCES state_store_test.cpp records_test.cpp checkpoint_records_test.cpp
  LIBS undertow::persistence undertow::math
  LABELS unit
  TIMEOUT 120)
