undertow_add_gtest(config_test SOURCES config_test.cpp LIBS undertow::config Eigen3::Eigen LABELS unit)
target_compile_definitions(config_test PRIVATE UNDERTOW_TEST_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
