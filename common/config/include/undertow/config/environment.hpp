#pragma once
// Integer settings a deployment overrides through the environment (e.g.
// UNDERTOW_DDS_HEARTBEAT_PERIOD_MS from a launcher profile's env map).

#include <optional>

namespace undertow::config {

/// The value of environment variable `name` as an integer in [lo, hi];
/// nullopt when it is unset or empty. Throws ConfigError (file "environment",
/// key `name`, "an integer in [lo, hi], got '...'") for anything else: a bad
/// override is an error, never ignored or clamped.
std::optional<long> envInteger(const char* name, long lo, long hi);

}  // namespace undertow::config
