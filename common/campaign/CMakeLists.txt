add_library(undertow_campaign
  src/trial_executor.cpp
  src/learning.cpp
  src/campaign.cpp
  src/report.cpp
  src/journal.cpp
)
add_library(undertow::campaign ALIAS undertow_campaign)
target_include_directories(undertow_campaign PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(undertow_campaign
  PUBLIC undertow::math undertow::planner undertow::gateway_core undertow::persistence
  PRIVATE undertow::config undertow::kinematics)
undertow_project_options(undertow_campaign)
