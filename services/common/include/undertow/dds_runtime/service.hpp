#pragma once
// The frame every service main() uses:
//
//   int main(int argc, char** argv) {
//     return undertow::dds::runService(argc, argv, {"planner", "Publishes the time-optimal plan."},
//                                      [](undertow::dds::ServiceContext& ctx) { ... return 0; });
//   }
//
// Command line: --help | --config FILE [--domain N] [--log-level L].
// Config: one YAML file; runService reads the common part
//
//   log_level: info                # debug | info | warn | error
//   dds:
//     domain_id: 0                 # env UNDERTOW_DDS_DOMAIN overrides, --domain overrides both
//     qos_file: ../dds/undertow_qos.xml   # relative to the YAML file
//     participant_profile: ""      # "" = localhost-only participant
//     participant_file: ""         # optional XML with that profile (relative to the YAML)
//     shared_memory: true          # localhost participant: false = UDP on 127.0.0.1 only
//                                  # (env UNDERTOW_DDS_SHARED_MEMORY=0|1 overrides; see runtime.hpp)
//     heartbeat_period_ms: 200
//     max_initial_peers: 32
//     thread_priority: 0           # SCHED_FIFO 1..99 of the participant's threads, 0 = inherit
//                                  # (env UNDERTOW_DDS_THREAD_PRIORITY overrides; runtime.hpp)
//     security:                    # DDS-Security (security.hpp); off unless enabled
//       enabled: false             # env UNDERTOW_DDS_SECURITY=on|off overrides
//       dir: ""                    # PKI dir (deploy/security/make_pki.sh), relative to the YAML;
//                                  #   files derived from identity (below)
//       identity: ""               # "" = the service name
//       identity_ca: ""            # each of these six overrides the file derived from dir
//       certificate: ""
//       private_key: ""
//       permissions_ca: ""
//       governance: ""
//       permissions: ""
//   Env UNDERTOW_DDS_SECURITY_DIR=DIR (undertow_launch --security-dir DIR) turns
//   security on with every file from DIR (the six keys above are then ignored).
//
// and hands the rest (ctx.config, e.g. ctx.config.child("planner")) to the body.
// Exit codes (exit_codes.hpp): 0 clean, 2 bad command line or config (ConfigError,
// QosError, SecurityError: message names file, key/profile and expectation),
// 1 any other failure; a body may return the others of exit_codes.hpp.
// SIGINT/SIGTERM: ctx.shutdown.requested() becomes true and the hook set with
// ctx.shutdown.onRequest() runs at once in the signal thread (the gateway
// aborts a running trial into the safe hold there, the supervisor sends
// CAMPAIGN_STOP); the body returns, and its Runtime (declared inside the
// body) deletes every DDS entity.

#include <atomic>
#include <chrono>
#include <functional>
#include <mutex>
#include <optional>
#include <string>
#include <thread>

#include "undertow/config/node.hpp"
#include "undertow/dds_runtime/log.hpp"
#include "undertow/dds_runtime/runtime.hpp"

namespace undertow::dds {

struct ServiceInfo {
  std::string name;         ///< e.g. "gateway"
  std::string description;  ///< one line for --help
};

struct CommandLine {
  std::string config_path;
  std::optional<int> domain_id;
  std::optional<std::string> log_level;
};

/// Parses argv. Throws std::invalid_argument on an unknown or incomplete option.
/// Returns std::nullopt when --help was given (usage printed to stdout).
std::optional<CommandLine> parseCommandLine(int argc, char** argv, const ServiceInfo& info);

/// The "dds" part of a service config, with overrides applied.
struct DdsSettings {
  int domain_id = 0;
  std::string qos_file;
  std::string participant_profile;
  std::string participant_file;
  bool shared_memory = true;
  int heartbeat_period_ms = 200;
  int max_initial_peers = 32;
  int thread_priority = 0;  ///< RuntimeOptions::thread_priority
  /// dds.security with env overrides; files still relative-resolved, identity
  /// derivation (dir + service name) done in runtimeOptions().
  struct Security {
    bool enabled = false;
    std::string dir, identity;
    SecurityOptions files;  ///< explicit files (empty = derived from dir)
  } security;
};
/// Reads root.dds (keys above; unknown keys rejected). Precedence for the
/// domain: --domain, then env UNDERTOW_DDS_DOMAIN, then dds.domain_id.
/// A deployment (undertow_launch --participant-file/--participant-profile)
/// overrides the participant with env UNDERTOW_DDS_PARTICIPANT_FILE and
/// UNDERTOW_DDS_PARTICIPANT_PROFILE (both non-empty to take effect), and the
/// heartbeat period with UNDERTOW_DDS_HEARTBEAT_PERIOD_MS (tether: shorter).
DdsSettings readDdsSettings(const config::Node& root, const CommandLine& cli);
RuntimeOptions runtimeOptions(const std::string& service, const DdsSettings& dds);

/// SIGINT/SIGTERM turned into a flag. Construct before any thread exists: it
/// blocks both signals in the calling thread (inherited by every later
/// thread) and waits for them in its own thread.
class ShutdownSignals {
 public:
  ShutdownSignals();
  ~ShutdownSignals();
  bool requested() const { return requested_.load(); }
  int signal() const { return signal_.load(); }
  /// Sleeps up to `timeout`; returns true if shutdown was requested.
  bool waitFor(std::chrono::milliseconds timeout) const;
  /// Requests shutdown (signal 0 = by the program) and runs the hook once.
  void request(int signal = 0);
  /// Sets the hook run once, in the requesting thread (for a signal: the
  /// signal thread, not a signal handler), when shutdown is first requested;
  /// a hook set after that runs at once. Pass {} to clear it: an object that
  /// sets a hook touching itself clears it in its destructor.
  void onRequest(std::function<void(int signal)> hook);

 private:
  std::atomic<bool> requested_{false};
  std::atomic<int> signal_{0};
  std::atomic<bool> stop_thread_{false};
  mutable std::mutex mutex_;
  mutable std::condition_variable cv_;
  std::mutex hook_mutex_;  ///< held while the hook runs: clearing it waits for a running hook
  std::function<void(int)> hook_;
  bool hook_ran_ = false;
  std::thread thread_;
};

struct ServiceContext {
  ServiceInfo info;
  config::Node config;  ///< the whole YAML file
  DdsSettings dds;
  Logger& log;
  ShutdownSignals& shutdown;
  /// The arm this service serves (runtime.hpp "Arms"): set by the service
  /// before it makes its Runtime (campaign.arm_name, gateway_service.arm_name).
  std::string arm;
  RuntimeOptions runtimeOptions() const {
    RuntimeOptions o = dds::runtimeOptions(info.name, dds);
    o.arm = arm;
    return o;
  }
};

int runService(int argc, char** argv, const ServiceInfo& info, const std::function<int(ServiceContext&)>& body);

}  // namespace undertow::dds
