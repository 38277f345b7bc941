#pragma once
// The environment overrides of undertow, all read here: every UNDERTOW_*
// variable a program reads is in kEnvironmentOverrides, and envValue() /
// envInteger() refuse a name that is not (std::logic_error: a typo in code is
// a bug, not a silently ignored setting). The launcher sets most of them from
// its flags and profile keys (deploy/README.md); docs/operations.md section 4
// is the same table for operators. An empty value counts as unset.
//
// | variable                              | read by                 | overrides                                   |
// | UNDERTOW_CAMPAIGN_CONFIG              | gateway, learning, synthesis, planner, supervisor | <service>_service.campaign_config |
// | UNDERTOW_STATE_DIR                    | learning, synthesis, supervisor | <service>_service.state_dir (durable state root) |
// | UNDERTOW_OUT_DIR                      | supervisor              | supervisor_service.out_dir                  |
// | UNDERTOW_LINGER_S                     | supervisor              | seconds to stay up after the campaign (0)   |
// | UNDERTOW_RESTART_COUNT                | supervisor              | set by the launcher: restarts so far        |
// | UNDERTOW_DDS_DOMAIN                   | every service           | dds.domain_id (0..232)                      |
// | UNDERTOW_DDS_HEARTBEAT_PERIOD_MS      | every service           | dds.heartbeat_period_ms (1..10000)          |
// | UNDERTOW_DDS_SHARED_MEMORY            | every service           | dds.shared_memory (0 or 1)                  |
// | UNDERTOW_DDS_THREAD_PRIORITY          | every service           | dds.thread_priority (0..99, SCHED_FIFO of the DDS threads) |
// | UNDERTOW_DDS_PARTICIPANT_FILE         | every service           | dds.participant_file (with _PROFILE)        |
// | UNDERTOW_DDS_PARTICIPANT_PROFILE      | every service           | dds.participant_profile                     |
// | UNDERTOW_DDS_SECURITY                 | every service           | dds.security.enabled (on / off)             |
// | UNDERTOW_DDS_SECURITY_DIR             | every service, launcher | dds.security.dir (certificates, keys)       |
// | UNDERTOW_GATEWAY_CORE_CONFIG          | gateway                 | gateway_service.core_config (another arm)   |
// | UNDERTOW_GATEWAY_WATCHDOG_TIMEOUT_MS  | gateway                 | gateway watchdog.timeout_ms (10..600000)    |
// | UNDERTOW_METRICS_ENABLED              | every service           | metrics.enabled (0 or 1)                    |
// | UNDERTOW_METRICS_PORT_BASE            | every service           | metrics.port = base + the service's index   |
// | UNDERTOW_METRICS_BIND_ADDRESS         | every service           | metrics.bind_address (an IPv4 address)      |

#include <cstddef>
#include <optional>

namespace undertow::config {

struct EnvironmentOverride {
  const char* name;      ///< UNDERTOW_...
  const char* read_by;   ///< which programs read it
  const char* meaning;   ///< what it overrides
};

/// The table above, in that order.
extern const EnvironmentOverride kEnvironmentOverrides[];
extern const std::size_t kEnvironmentOverrideCount;

/// The value of `name` (which must be in kEnvironmentOverrides, else
/// std::logic_error); nullptr when unset or empty. The pointer is getenv's.
const char* envValue(const char* name);

/// The value of environment variable `name` as an integer in [lo, hi];
/// nullopt when it is unset or empty. Throws ConfigError (file "environment",
/// key `name`, "an integer in [lo, hi], got '...'") for anything else: a bad
/// override is an error, never ignored or clamped. `name` as for envValue().
std::optional<long> envInteger(const char* name, long lo, long hi);

}  // namespace undertow::config
