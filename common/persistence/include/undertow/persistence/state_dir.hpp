#pragma once
// Where a service keeps its durable state.
//
// A deployment gives one state root (service YAML key <service>_service.state_dir,
// overridden by env UNDERTOW_STATE_DIR, which undertow_launch --state-dir sets);
// each service uses its own subdirectory <root>/<service>, so services never
// share files. An empty root means no persistence (the local demo's default).
// A relative root is relative to the service's working directory (like
// out_dir), not to the YAML file.

#include <string>

namespace undertow::persistence {

/// The state directory of `service`: "" when both `env_value` (nullptr or ""
/// = unset) and `configured_root` are empty; otherwise <root>/<service> with
/// root = env_value if set, else configured_root.
std::string serviceStateDirectory(const std::string& configured_root, const char* env_value,
                                  const std::string& service);

}  // namespace undertow::persistence
