#include "undertow/persistence/state_dir.hpp"

namespace undertow::persistence {

std::string serviceStateDirectory(const std::string& configured_root, const char* env_value,
                                  const std::string& service) {
  std::string root = (env_value != nullptr && *env_value != '\0') ? std::string(env_value) : configured_root;
  if (root.empty()) return "";
  while (root.size() > 1 && root.back() == '/') root.pop_back();
  return root + "/" + service;
}

}  // namespace undertow::persistence
