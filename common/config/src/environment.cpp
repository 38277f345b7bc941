#include "undertow/config/environment.hpp"

#include <cstdlib>
#include <cstring>
#include <stdexcept>
#include <string>

#include "undertow/config/node.hpp"

namespace undertow::config {

const EnvironmentOverride kEnvironmentOverrides[] = {
    {"UNDERTOW_CAMPAIGN_CONFIG", "gateway, learning, synthesis, planner, supervisor", "<service>_service.campaign_config"},
    {"UNDERTOW_STATE_DIR", "learning, synthesis, supervisor", "<service>_service.state_dir (durable state root)"},
    {"UNDERTOW_OUT_DIR", "supervisor", "supervisor_service.out_dir"},
    {"UNDERTOW_LINGER_S", "supervisor", "seconds to stay up after the campaign (0)"},
    {"UNDERTOW_RESTART_COUNT", "supervisor", "set by the launcher: restarts so far"},
    {"UNDERTOW_DDS_DOMAIN", "every service", "dds.domain_id (0..232)"},
    {"UNDERTOW_DDS_HEARTBEAT_PERIOD_MS", "every service", "dds.heartbeat_period_ms (1..10000)"},
    {"UNDERTOW_DDS_SHARED_MEMORY", "every service", "dds.shared_memory (0 or 1)"},
    {"UNDERTOW_DDS_THREAD_PRIORITY", "every service", "dds.thread_priority (0..99, SCHED_FIFO of the DDS threads)"},
    {"UNDERTOW_DDS_PARTICIPANT_FILE", "every service", "dds.participant_file (with _PROFILE)"},
    {"UNDERTOW_DDS_PARTICIPANT_PROFILE", "every service", "dds.participant_profile"},
    {"UNDERTOW_DDS_SECURITY", "every service", "dds.security.enabled (on / off)"},
    {"UNDERTOW_DDS_SECURITY_DIR", "every service, launcher", "dds.security.dir (certificates, keys)"},
    {"UNDERTOW_GATEWAY_CORE_CONFIG", "gateway", "gateway_service.core_config (another arm's gateway)"},
    {"UNDERTOW_GATEWAY_WATCHDOG_TIMEOUT_MS", "gateway", "gateway watchdog.timeout_ms (10..600000)"},
    {"UNDERTOW_METRICS_ENABLED", "every service", "metrics.enabled (0 or 1)"},
    {"UNDERTOW_METRICS_PORT_BASE", "every service", "metrics.port = base + the service's index"},
    {"UNDERTOW_METRICS_BIND_ADDRESS", "every service", "metrics.bind_address (an IPv4 address)"},
};
const std::size_t kEnvironmentOverrideCount = sizeof kEnvironmentOverrides / sizeof kEnvironmentOverrides[0];

const char* envValue(const char* name) {
  bool known = false;
  for (std::size_t i = 0; i < kEnvironmentOverrideCount && !known; ++i) {
    known = std::strcmp(kEnvironmentOverrides[i].name, name) == 0;
  }
  if (!known) throw std::logic_error(std::string("environment override '") + name + "' is not in kEnvironmentOverrides");
  const char* env = std::getenv(name);
  return env == nullptr || *env == '\0' ? nullptr : env;
}

std::optional<long> envInteger(const char* name, long lo, long hi) {
  const char* env = envValue(name);
  if (env == nullptr) return std::nullopt;
  char* end = nullptr;
  const long v = std::strtol(env, &end, 10);
  if (end == env || *end != '\0' || v < lo || v > hi) {
    throw ConfigError("environment", name,
                      "an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "], got '" + env + "'");
  }
  return v;
}

}  // namespace undertow::config
