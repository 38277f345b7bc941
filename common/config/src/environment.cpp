#include "undertow/config/environment.hpp"

#include <cstdlib>
#include <string>

#include "undertow/config/node.hpp"

namespace undertow::config {

std::optional<long> envInteger(const char* name, long lo, long hi) {
  const char* env = std::getenv(name);
  if (env == nullptr || *env == '\0') return std::nullopt;
  char* end = nullptr;
  const long v = std::strtol(env, &end, 10);
  if (end == env || *end != '\0' || v < lo || v > hi) {
    throw ConfigError("environment", name,
                      "an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "], got '" + env + "'");
  }
  return v;
}

}  // namespace undertow::config
