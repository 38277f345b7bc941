// undertow: the operator's command line (in the style of the ros2 CLI), thin
// over operator_core.hpp.
//
//   undertow [--config FILE] [--domain N] [--timeout S] [--arm NAME]
//            [--security-dir DIR] [--identity NAME] COMMAND
//     status                     services, campaign, stage, progress, last trial
//     list                       services seen and the topics
//     estop [NOTE]               e-stop: the arm to the safe hold, trials refused
//     stop [NOTE]                stop the newest campaign (the arm holds; resumable)
//     resume                     resume the newest campaign (clears stop and e-stop)
//     echo TOPIC [--count N]     joint_state | trial_result | plan | report, live
//     agent [--socket PATH]      the e-stop agent (operator_core.hpp "E-stop agent"): keeps
//                                an authenticated participant matched to the gateways and
//                                takes e-stops on PATH (default estop_agent_protocol.hpp's
//                                kEstopAgentSocket, env UNDERTOW_ESTOP_AGENT), until SIGINT/SIGTERM
//
// DDS settings: the `dds:` section of FILE (default config/services/operator.yaml,
// installed: <prefix>/share/undertow/config/services/operator.yaml), with the
// services' overrides: --domain, env UNDERTOW_DDS_DOMAIN, the participant and
// security variables (UNDERTOW_DDS_SECURITY_DIR: identity "operator");
// --security-dir DIR turns DDS-Security on with that PKI directory, --identity
// NAME picks another identity of it (make_pki.sh's "viewer" may watch, not command).
// --arm NAME: only that arm (operator_core.hpp "Arms"); without it every arm.
// Exit codes: 0 done (estop: confirmed by the gateway; stop/resume: matched by
// the command reader of every gateway, learning and supervisor seen), 1 not done (no reader,
// no campaign, e-stop not confirmed), 2 bad command line or configuration.

#include <unistd.h>

#include <iostream>
#include <string>
#include <vector>

#include "estop_agent_protocol.hpp"
#include "estop_priority.hpp"
#include "operator_core.hpp"
#include "undertow/dds_runtime/exit_codes.hpp"
#include "undertow/dds_runtime/install_layout.hpp"
#include "undertow/dds_runtime/service.hpp"
#include "undertow/gateway/arm_claim.hpp"

namespace {

int usage(int rc) {
  (rc == 0 ? std::cout : std::cerr)
      << "usage: undertow [--config FILE] [--domain N] [--timeout S] [--arm NAME] [--security-dir DIR] [--identity NAME] COMMAND\n"
         "  status | list | estop [NOTE] | stop [NOTE] | resume | echo TOPIC [--count N] | agent [--socket PATH]\n"
         "  TOPIC: joint_state | trial_result | plan | report\n"
         "  --arm NAME: that arm only (commands, status, echo; resume: its newest campaign); default every arm\n"
         "Exit codes: 0 done, 1 not done (nothing matched, not confirmed, refused by the permissions), 2 bad command line or config.\n";
  return rc;
}

std::string defaultConfig() {
  if (const std::string data = undertow::dds::installedDataDir(); !data.empty())
    return data + "/config/services/operator.yaml";
  return UNDERTOW_OPERATOR_CONFIG;
}

std::string issuer() {
  char host[256] = {};
  ::gethostname(host, sizeof host - 1);
  const char* user = ::getenv("USER");
  return std::string("operator:") + (user ? user : "?") + "@" + host;
}

}  // namespace

int main(int argc, char** argv) {
  namespace ud = undertow::dds;
  const auto process_start = std::chrono::steady_clock::now();
  const long long main_unix_ns =
      std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::system_clock::now().time_since_epoch()).count();
  const auto since_start = [&process_start](std::chrono::steady_clock::time_point t) {
    return std::chrono::duration<double, std::milli>(t - process_start).count();
  };
  std::string config_path = defaultConfig();
  ud::CommandLine cli;
  double timeout_s = 0;
  int count = 0;
  std::string arm, security_dir, identity;
  std::string agent_socket = ::getenv("UNDERTOW_ESTOP_AGENT") ? ::getenv("UNDERTOW_ESTOP_AGENT") : undertow::ops::kEstopAgentSocket;
  std::vector<std::string> words;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&]() -> const char* { return i + 1 < argc ? argv[++i] : nullptr; };
    if (a == "--help" || a == "-h") return usage(0);
    if (a == "--arm" || a == "--security-dir" || a == "--identity" || a == "--socket") {
      const char* v = value();
      if (v == nullptr || *v == '\0') return usage(2);
      (a == "--arm" ? arm : a == "--security-dir" ? security_dir : a == "--socket" ? agent_socket : identity) = v;
      if (a == "--arm" && !undertow::gateway::isArmName(arm)) {
        std::cerr << "undertow: --arm '" << arm << "': " << undertow::gateway::kArmNameExpectation << "\n";
        return 2;
      }
    } else if (a == "--config" || a == "--domain" || a == "--timeout" || a == "--count") {
      const char* v = value();
      if (v == nullptr) return usage(2);
      char* end = nullptr;
      if (a == "--config") {
        config_path = v;
      } else if (a == "--domain") {
        const long d = std::strtol(v, &end, 10);
        if (*end != '\0' || d < 0 || d > 232) return usage(2);
        cli.domain_id = static_cast<int>(d);
      } else if (a == "--timeout") {
        timeout_s = std::strtod(v, &end);
        if (*end != '\0' || !(timeout_s > 0)) return usage(2);
      } else {
        count = static_cast<int>(std::strtol(v, &end, 10));
        if (*end != '\0' || count < 0) return usage(2);
      }
    } else {
      words.push_back(a);
    }
  }
  if (words.empty()) return usage(2);
  const std::string cmd = words[0];
  try {
    const auto root = undertow::config::Node::loadFile(config_path);
    root.rejectUnknownKeys({"log_level", "dds"});
    ud::DdsSettings dds = ud::readDdsSettings(root, cli);
    if (!security_dir.empty()) {
      dds.security.enabled = true;
      dds.security.dir = security_dir;
    }
    if (!identity.empty()) dds.security.identity = identity;
    ud::ShutdownSignals signals;
    ud::RuntimeOptions options = ud::runtimeOptions("operator", dds);
    options.arm = arm;
    ud::Runtime rt(options);
    const double participant_ms = since_start(std::chrono::steady_clock::now());
    using std::chrono::milliseconds;
    const auto ms = [&](double dflt) { return milliseconds(static_cast<long long>((timeout_s > 0 ? timeout_s : dflt) * 1000)); };
    if (cmd == "status" || cmd == "list") {
      const auto status = undertow::ops::collectStatus(rt, ms(std::max(1.0, 3.0 * dds.heartbeat_period_ms / 1000.0)));
      if (cmd == "status") {
        undertow::ops::printStatus(status, dds.domain_id, std::cout);
      } else {
        std::cout << "services:";
        for (const auto& s : status.services) std::cout << " " << s.service;
        std::cout << "\n";
        undertow::ops::printTopics(std::cout);
      }
      return 0;
    }
    if (cmd == "estop" || cmd == "stop" || cmd == "resume") {
      const auto kind = cmd == "estop" ? undertow::ops::CommandKind::Estop
                        : cmd == "stop" ? undertow::ops::CommandKind::Stop
                                        : undertow::ops::CommandKind::Resume;
      const double send_ms = since_start(std::chrono::steady_clock::now());
      const auto o = undertow::ops::sendCommand(rt, kind, issuer(), words.size() > 1 ? words[1] : "", ms(5.0));
      std::cout << cmd << ": " << o.message;
      if (o.sent) {
        // Every *_ms from main()'s start (the figures of docs/operations.md 1b).
        const auto peer = rt.firstParticipantDiscovered();
        const auto authenticated = rt.firstParticipantAuthenticated();
        const auto at = [send_ms](double t) { return t < 0 ? -1.0 : send_ms + t; };
        char priority[32];
        undertow::ops::describePriority(priority, sizeof priority);  // the entry's (front.cpp) for an e-stop
        std::cout << " (first_write_unix_ns=" << o.first_write_unix_ns << " main_unix_ns=" << main_unix_ns
                  << " participant_ms=" << participant_ms << " peer_ms=" << (peer ? since_start(*peer) : -1.0)
                  << " authenticated_ms=" << (authenticated ? since_start(*authenticated) : -1.0)
                  << " matched_ms=" << at(o.matched_ms) << " acknowledged_ms=" << at(o.acknowledged_ms)
                  << " confirmed_ms=" << at(o.confirmed_ms) << " priority=" << priority << " guid=" << rt.guidPrefix() << ")";
      }
      std::cout << "\n";
      return (kind == undertow::ops::CommandKind::Estop ? o.confirmed : o.reached) ? 0 : 1;
    }
    if (cmd == "agent") {
      if (words.size() != 1 || !arm.empty()) return usage(2);
      return undertow::ops::runEstopAgent(rt, agent_socket, dds.domain_id, std::cerr, [&]() { return !signals.requested(); });
    }
    if (cmd == "echo") {
      if (words.size() != 2) return usage(2);
      const int n = undertow::ops::echo(rt, words[1], std::cout, count, timeout_s > 0 ? ms(0) : milliseconds(0),
                                        [&]() { return !signals.requested(); });
      if (n < 0) return usage(2);
      return 0;
    }
    return usage(2);
  } catch (const undertow::config::ConfigError& e) {
    std::cerr << "undertow: invalid configuration: " << e.what() << "\n";
    return ud::exit_code::kBadConfig;
  } catch (const ud::QosError& e) {
    std::cerr << "undertow: invalid DDS QoS profile: " << e.what() << "\n";
    return ud::exit_code::kBadConfig;
  } catch (const ud::SecurityError& e) {
    std::cerr << "undertow: invalid DDS security configuration: " << e.what() << "\n";
    return ud::exit_code::kBadConfig;
  } catch (const std::exception& e) {
    std::cerr << "undertow: " << e.what() << "\n";
    return ud::exit_code::kFailed;
  }
}
