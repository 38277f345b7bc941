# Label resume, not unit: every bit flip and truncation of a record (5 s), concurrent
# writers and readers (4 s) and kill -9 of forked writers take ~14 s, not seconds.
undertow_add_gtest(persistence_test
  SOURCES state_store_test.cpp records_test.cpp checkpoint_records_test.cpp
  LIBS undertow::persistence undertow::math
  LABELS resume
  TIMEOUT 120)
