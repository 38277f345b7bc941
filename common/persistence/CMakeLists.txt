# undertow::persistence: durable state directory (atomic write-temp/fsync/rename,
# header with magic, version, length and CRC-32) and the typed records a campaign
# needs to resume (trial results, learned patterns, learning progress, learner
# checkpoints, campaign records, signatures), FNV-1a digests, state directory layout.
# Plain C++17 + Eigen, no DDS. Uses only the trial types (undertow::trial), not
# the gateway core.
add_library(undertow_persistence
  src/crc32.cpp
  src/state_store.cpp
  src/binary_codec.cpp
  src/records.cpp
  src/digest.cpp
  src/state_dir.cpp
)
add_library(undertow::persistence ALIAS undertow_persistence)
target_include_directories(undertow_persistence PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(undertow_persistence PUBLIC Eigen3::Eigen undertow::math undertow::trial)
undertow_project_options(undertow_persistence)
