// undertow_launch: starts the services of a deployment profile (deploy/*.yaml)
// as separate processes, waits for the one named `wait_for` to exit (or for
// SIGINT/SIGTERM), then stops the others with SIGTERM (SIGKILL after
// stop_timeout_s) and exits with the waited service's exit code. Restarts a
// service that crashed, if the profile says so.
//
// Stopping (a signal, or wait_for exited) runs in two steps: first every
// service except the gateways (name starting with "gateway"), all at once
// (the supervisor sends CAMPAIGN_STOP at once on SIGTERM: the gateway aborts a
// running trial into the safe hold), then, once they are gone (or after
// stop_timeout_s), the gateways (SIGTERM aborts a trial still running into
// the hold; the gateway exits after it). SIGKILL only after stop_timeout_s
// of a step. Exit code (services/common/.../exit_codes.hpp): the waited
// service's (0 done, 1 failed, 3 stopped, ...), also when a signal stopped
// it (the supervisor then exits 3; 3 if it was killed); with no waited
// service (the vehicle) the first non-zero code of a service during the
// stop (the gateway exits 3 when the signal interrupted a trial), else 0;
// 1 when a service could not be started.
//
//   undertow_launch --profile deploy/local.yaml [--domain N] [--bin-dir DIR] [--only a,b] [--log-dir DIR]
//                   [--campaign FILE] [--out DIR] [--linger S] [--metrics-port-base B]
//                   [--state-dir DIR] [--participant-file F] [--participant-profile P]
// --campaign sets UNDERTOW_CAMPAIGN_CONFIG (every service runs that experiment
// instead of its YAML's campaign_config); --out sets UNDERTOW_OUT_DIR (the
// supervisor's report directory); --linger sets UNDERTOW_LINGER_S (the
// supervisor stays up S seconds after the campaign, so the services' metrics
// can still be scraped); --metrics-port-base sets UNDERTOW_METRICS_PORT_BASE
// (service i of gateway, learning, synthesis, planner, supervisor serves its
// metrics on B + i; 0 = ephemeral ports; see service_metrics.hpp);
// --state-dir sets UNDERTOW_STATE_DIR (durable state root: each service keeps
// its state in DIR/<service>, see persistence/state_dir.hpp);
// --participant-file / --participant-profile set UNDERTOW_DDS_PARTICIPANT_FILE /
// UNDERTOW_DDS_PARTICIPANT_PROFILE (the DDS participant of every service,
// e.g. /etc/undertow/tether.xml (deploy/tether/README.md) + tether_topside; both are needed).
// A command-line flag overrides the profile's key or env entry of the same
// variable. Relative paths of flags are made absolute against the launcher's
// working directory, relative paths in the profile against the profile file.
// --security-dir sets UNDERTOW_DDS_SECURITY_DIR (DDS-Security on, every
// service's certificate, key and documents from that PKI directory, named
// after the service: deploy/security/README.md); the profile key security_dir
// (relative to the profile) does the same unless the launcher's environment or
// --security-dir already chose a directory; --no-security sets
// UNDERTOW_DDS_SECURITY=off (wins over both).
// --metrics-bind-address A sets UNDERTOW_METRICS_BIND_ADDRESS (every service's
// metrics listen on IPv4 address A instead of their YAML's bind_address); the
// profile key metrics_bind_address does the same unless the launcher's
// environment already sets it (a host's own address, e.g. from the systemd
// unit, wins over the deployment's); an address that is not dotted IPv4 is
// refused (exit 2) naming the profile or the flag.
// --log-dir DIR: each service's stdout and stderr go to DIR/<name>.log
// (created; appended to across restarts) instead of the launcher's; the
// launcher's own lines stay on its stderr.
//
// Profile:
//   deployment: local
//   domain_id: 42                 # passed to every service as --domain (--domain overrides)
//   wait_for: supervisor          # "" = run until a signal
//   stop_timeout_s: 5
//   state_dir: ""                 # optional: UNDERTOW_STATE_DIR ("" = no durable state)
//   participant_file: ""          # optional: UNDERTOW_DDS_PARTICIPANT_FILE (relative to the profile)
//   participant_profile: ""       # optional: UNDERTOW_DDS_PARTICIPANT_PROFILE
//   env: {NAME: value, ...}       # optional: set for every service (before the flags)
//   security_dir: /etc/undertow/pki   # optional: DDS-Security on (deploy/security/README.md)
//   metrics_bind_address: 0.0.0.0 # optional: UNDERTOW_METRICS_BIND_ADDRESS (vehicle.yaml: the topside scrapes it)
//   restart:                      # optional, default policy never
//     policy: on-crash            # never | on-crash
//     max_restarts: 5             # per service, over the launcher's lifetime (>= 0)
//     backoff_ms: 200             # wait before each restart [ms] (>= 0)
//   services:
//     - {name: gateway, config: ../config/services/gateway.yaml}   # relative to the profile
//     - {name: learning, config: ..., restart: {policy: never}}   # per-service override (keys as above)
// on-crash restarts a service that died of a signal (kill -9, segfault, abort)
// or exited with a code outside exit_codes.hpp's table (0 done, 1 failure it
// reported, 2 bad configuration, 3 stopped, 4 refused): those are final. Nothing is restarted once the
// launcher is stopping (signal received, or wait_for exited). Each restart is
// logged (msg="service restarted" service=... pid=... restart=k exit_code=...);
// a service beyond max_restarts ends the launch like a failed service.
// Executables: <bin-dir>/<name>/undertow_<name> (default: an installed launcher's
// <prefix>/libexec/undertow, install_layout.hpp; else this build's services/);
// one that cannot be started ends the launch with exit code 1 (127 for a
// restart that cannot be started).
// Each service gets env UNDERTOW_RESTART_COUNT (0 at the first start, k at
// the k-th restart) and is started with PR_SET_PDEATHSIG = SIGTERM: if the launcher
// itself is killed (kill -9), its services are stopped, not orphaned.

#include <arpa/inet.h>
#include <signal.h>
#include <fcntl.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <chrono>
#include <filesystem>
#include <iostream>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <yaml-cpp/yaml.h>

#include "undertow/config/environment.hpp"
#include "undertow/config/node.hpp"
#include "undertow/dds_runtime/exit_codes.hpp"
#include "undertow/dds_runtime/install_layout.hpp"
#include "undertow/dds_runtime/log.hpp"

extern char** environ;

namespace {

using Clock = std::chrono::steady_clock;

volatile sig_atomic_t g_signal = 0;
void onSignal(int s) { g_signal = s; }

struct RestartPolicy {
  bool on_crash = false;
  int max_restarts = 5;
  int backoff_ms = 200;
};

struct Service {
  std::string name, config;
  RestartPolicy restart;
  pid_t pid = -1;
  bool running = false;
  int exit_code = -1;
  bool crashed = false;        ///< died of a signal or exited with a code outside exit_codes.hpp
  int restarts = 0;
  bool restart_pending = false;
  Clock::time_point restart_at;
};

int usage(int rc) {
  std::cout << "usage: undertow_launch --profile FILE [--domain N] [--bin-dir DIR] [--only a,b,...] [--log-dir DIR]\n"
               "                       [--campaign FILE] [--out DIR] [--linger S] [--metrics-port-base B]\n"
               "                       [--state-dir DIR] [--participant-file F] [--participant-profile P]\n"
               "                       [--security-dir PKI_DIR | --no-security] [--metrics-bind-address A]\n"
               "Starts the services of a deployment profile as separate processes (see deploy/README.md).\n";
  return rc;
}

RestartPolicy readRestart(const undertow::config::Node& node, RestartPolicy base) {
  node.rejectUnknownKeys({"policy", "max_restarts", "backoff_ms"});
  if (node.has("policy")) base.on_crash = node.getEnum("policy", {"never", "on-crash"}) == "on-crash";
  if (node.has("max_restarts")) {
    base.max_restarts = node.get<int>("max_restarts");
    if (base.max_restarts < 0) node.fail("max_restarts", "an integer >= 0");
  }
  if (node.has("backoff_ms")) {
    base.backoff_ms = node.get<int>("backoff_ms");
    if (base.backoff_ms < 0) node.fail("backoff_ms", "an integer >= 0 [ms]");
  }
  return base;
}

bool isIPv4(const std::string& address) {
  in_addr parsed{};
  return ::inet_pton(AF_INET, address.c_str(), &parsed) == 1;
}

std::string absolute(const std::string& path) {
  if (path.empty()) return path;
  std::error_code ec;
  const auto p = std::filesystem::absolute(path, ec);
  return ec ? path : p.lexically_normal().string();
}

}  // namespace

int main(int argc, char** argv) {
  undertow::dds::Logger log("launcher");
  std::string profile, bin_dir = undertow::dds::installedServicesDir(), only;
  if (bin_dir.empty()) bin_dir = UNDERTOW_SERVICES_BIN_DIR;
  std::string log_dir;
  int domain = -1;
  std::map<std::string, std::string> flag_env;  // applied after the profile's
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--help" || a == "-h") return usage(0);
    if (a == "--no-security") {  // overrides --security-dir and the profile's security_dir
      flag_env["UNDERTOW_DDS_SECURITY"] = "off";
      continue;
    }
    if (i + 1 >= argc) return usage(2);
    if (a == "--profile") profile = argv[++i];
    else if (a == "--domain") domain = std::atoi(argv[++i]);
    else if (a == "--bin-dir") bin_dir = argv[++i];
    else if (a == "--only") only = argv[++i];
    else if (a == "--log-dir") log_dir = absolute(argv[++i]);
    else if (a == "--campaign") flag_env["UNDERTOW_CAMPAIGN_CONFIG"] = argv[++i];
    else if (a == "--out") flag_env["UNDERTOW_OUT_DIR"] = argv[++i];
    else if (a == "--linger") flag_env["UNDERTOW_LINGER_S"] = argv[++i];
    else if (a == "--metrics-port-base") flag_env["UNDERTOW_METRICS_PORT_BASE"] = argv[++i];
    else if (a == "--state-dir") flag_env["UNDERTOW_STATE_DIR"] = absolute(argv[++i]);
    else if (a == "--participant-file") flag_env["UNDERTOW_DDS_PARTICIPANT_FILE"] = absolute(argv[++i]);
    else if (a == "--participant-profile") flag_env["UNDERTOW_DDS_PARTICIPANT_PROFILE"] = argv[++i];
    else if (a == "--security-dir") flag_env["UNDERTOW_DDS_SECURITY_DIR"] = absolute(argv[++i]);
    else if (a == "--metrics-bind-address") flag_env["UNDERTOW_METRICS_BIND_ADDRESS"] = argv[++i];
    else return usage(2);
  }
  if (profile.empty()) return usage(2);
  if (!log_dir.empty()) {
    std::error_code ec;
    std::filesystem::create_directories(log_dir, ec);
    if (ec) {
      log.error("cannot create the log directory", {{"dir", log_dir}, {"error", ec.message()}});
      return 2;
    }
  }
  if (const auto it = flag_env.find("UNDERTOW_METRICS_BIND_ADDRESS"); it != flag_env.end() && !isIPv4(it->second)) {
    log.error("invalid command line", {{"error", "--metrics-bind-address: an IPv4 address such as 0.0.0.0, got '" +
                                                     it->second + "'"}});
    return 2;
  }

  std::vector<Service> services;
  std::string wait_for;
  double stop_timeout_s = 5;
  std::map<std::string, std::string> profile_env;
  try {
    const auto root = undertow::config::Node::loadFile(profile);
    root.rejectUnknownKeys({"deployment", "domain_id", "wait_for", "stop_timeout_s", "services", "restart", "env",
                            "state_dir", "participant_file", "participant_profile", "security_dir",
                            "metrics_bind_address"});
    if (const std::string a = root.get<std::string>("metrics_bind_address", ""); !a.empty()) {
      if (!isIPv4(a)) root.fail("metrics_bind_address", "an IPv4 address such as 0.0.0.0 or this host's tether address");
      const char* env = undertow::config::envValue("UNDERTOW_METRICS_BIND_ADDRESS");
      if (env == nullptr || *env == '\0') profile_env["UNDERTOW_METRICS_BIND_ADDRESS"] = a;
    }
    if (const std::string d = root.get<std::string>("security_dir", ""); !d.empty()) {
      const char* env = undertow::config::envValue("UNDERTOW_DDS_SECURITY_DIR");
      if (env == nullptr || *env == '\0') profile_env["UNDERTOW_DDS_SECURITY_DIR"] = root.resolvePath(d);
    }
    if (domain < 0) domain = root.get<int>("domain_id", 0);
    wait_for = root.get<std::string>("wait_for", "");
    stop_timeout_s = root.get<double>("stop_timeout_s", 5.0);
    if (!(stop_timeout_s >= 0.0) || stop_timeout_s > 3600.0) root.fail("stop_timeout_s", "seconds in [0, 3600]");
    RestartPolicy restart;
    if (root.has("restart")) restart = readRestart(root.child("restart"), restart);
    if (root.has("env")) {
      // The config facade validates; yaml-cpp lists the map's entries.
      const YAML::Node env = YAML::LoadFile(profile)["env"];
      if (!env.IsMap()) root.fail("env", "a map of environment variable names to scalar values");
      for (const auto& kv : env) {
        const std::string name = kv.first.as<std::string>();
        if (!kv.second.IsScalar() || name.empty() || name.find('=') != std::string::npos)
          root.fail("env." + name, "a scalar value for an environment variable name without '='");
        profile_env[name] = kv.second.as<std::string>();
      }
    }
    if (const auto v = root.get<std::string>("state_dir", ""); !v.empty()) profile_env["UNDERTOW_STATE_DIR"] = root.resolvePath(v);
    if (const auto v = root.get<std::string>("participant_file", ""); !v.empty())
      profile_env["UNDERTOW_DDS_PARTICIPANT_FILE"] = root.resolvePath(v);
    if (const auto v = root.get<std::string>("participant_profile", ""); !v.empty())
      profile_env["UNDERTOW_DDS_PARTICIPANT_PROFILE"] = v;
    std::set<std::string> selected;
    std::stringstream ss(only);
    for (std::string s; std::getline(ss, s, ',');) selected.insert(s);
    std::set<std::string> unmatched = selected;
    const auto list = root.child("services");
    for (std::size_t i = 0; i < list.size(); ++i) {
      const auto s = list.at(i);
      s.rejectUnknownKeys({"name", "config", "restart"});
      Service svc;
      svc.name = s.get<std::string>("name");
      svc.config = s.resolvePath(s.get<std::string>("config"));
      svc.restart = s.has("restart") ? readRestart(s.child("restart"), restart) : restart;
      if (selected.empty() || selected.count(svc.name)) services.push_back(svc);
      unmatched.erase(svc.name);
    }
    if (!unmatched.empty()) root.fail("services", "a service named '" + *unmatched.begin() + "' (given to --only)");
  } catch (const undertow::config::ConfigError& e) {
    log.error("invalid deployment profile", {{"error", e.what()}});
    return 2;
  }
  if (!wait_for.empty() && std::none_of(services.begin(), services.end(), [&](const Service& s) { return s.name == wait_for; })) {
    wait_for.clear();
  }
  // Environment of every service: the launcher's, then the profile's, then the flags'.
  for (const auto& [k, v] : profile_env) ::setenv(k.c_str(), v.c_str(), 1);
  for (const auto& [k, v] : flag_env) ::setenv(k.c_str(), v.c_str(), 1);

  struct sigaction sa {};
  sa.sa_handler = onSignal;
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);

  // fork + exec so that each service gets SIGTERM if the launcher dies
  // without stopping it (kill -9): no orphaned service keeps running.
  const pid_t launcher_pid = ::getpid();
  auto spawn = [&](Service& s, int restart_count) {
    const std::string exe = bin_dir + "/" + s.name + "/undertow_" + s.name;
    if (::access(exe.c_str(), X_OK) != 0) {
      log.error("cannot start service", {{"service", s.name}, {"exe", exe}, {"error", std::strerror(errno)}});
      return false;
    }
    std::vector<std::string> args{exe, "--config", s.config, "--domain", std::to_string(domain)};
    std::vector<char*> av;
    for (auto& a : args) av.push_back(a.data());
    av.push_back(nullptr);
    // Environment: the launcher's, plus how often this service was restarted.
    std::vector<std::string> env_strings;
    for (char** e = environ; *e != nullptr; ++e)
      if (std::strncmp(*e, "UNDERTOW_RESTART_COUNT=", 23) != 0) env_strings.emplace_back(*e);
    env_strings.push_back("UNDERTOW_RESTART_COUNT=" + std::to_string(restart_count));
    std::vector<char*> ev;
    for (auto& e : env_strings) ev.push_back(e.data());
    ev.push_back(nullptr);
    const std::string log_file = log_dir.empty() ? "" : log_dir + "/" + s.name + ".log";
    const pid_t pid = ::fork();
    if (pid < 0) {
      log.error("cannot start service", {{"service", s.name}, {"exe", exe}, {"error", std::strerror(errno)}});
      return false;
    }
    if (pid == 0) {
      // Child: only async-signal-safe calls until execve.
      sigset_t none;
      sigemptyset(&none);
      sigprocmask(SIG_SETMASK, &none, nullptr);
      struct sigaction dfl {};
      dfl.sa_handler = SIG_DFL;
      sigaction(SIGINT, &dfl, nullptr);
      sigaction(SIGTERM, &dfl, nullptr);
      ::prctl(PR_SET_PDEATHSIG, SIGTERM);
      if (::getppid() != launcher_pid) ::_exit(127);  // the launcher died before prctl
      if (!log_file.empty()) {
        const int fd = ::open(log_file.c_str(), O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0644);
        if (fd < 0 || ::dup2(fd, STDOUT_FILENO) < 0 || ::dup2(fd, STDERR_FILENO) < 0) ::_exit(127);
      }
      ::execve(exe.c_str(), av.data(), ev.data());
      ::_exit(127);
    }
    s.pid = pid;
    s.running = true;
    return true;
  };
  bool start_failed = false;
  for (auto& s : services) {
    if (!spawn(s, 0)) {
      start_failed = true;
      break;
    }
    log.info("service started", {{"service", s.name}, {"pid", static_cast<long>(s.pid)}, {"domain", domain},
                                 {"exe", bin_dir + "/" + s.name + "/undertow_" + s.name}, {"config", s.config},
                                 {"restart", s.restart.on_crash ? "on-crash" : "never"}});
  }

  bool stopping = false;
  auto reap = [&](bool block) {
    for (auto& s : services) {
      if (!s.running) continue;
      int st = 0;
      if (::waitpid(s.pid, &st, block ? 0 : WNOHANG) == s.pid) {
        s.running = false;
        s.exit_code = WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
        s.crashed = WIFSIGNALED(st) || !undertow::dds::exit_code::isFinal(s.exit_code);
        if (WIFSIGNALED(st)) {
          log.warn("service exited", {{"service", s.name}, {"pid", static_cast<long>(s.pid)},
                                      {"exit_code", s.exit_code}, {"signal", WTERMSIG(st)}});
        } else {
          log.info("service exited", {{"service", s.name}, {"pid", static_cast<long>(s.pid)}, {"exit_code", s.exit_code}});
        }
        if (!stopping && !g_signal && s.crashed && s.restart.on_crash) {
          if (s.restarts < s.restart.max_restarts) {
            s.restart_pending = true;
            s.restart_at = Clock::now() + std::chrono::milliseconds(s.restart.backoff_ms);
          } else {
            log.error("service crashed too often, not restarted",
                      {{"service", s.name}, {"restarts", s.restarts}, {"max_restarts", s.restart.max_restarts}});
          }
        }
      }
    }
  };
  int rc = start_failed ? 1 : 0;
  for (;;) {
    reap(false);
    if (g_signal || start_failed) break;
    for (auto& s : services) {
      if (!s.restart_pending || Clock::now() < s.restart_at) continue;
      s.restart_pending = false;
      const int previous = s.exit_code;
      if (spawn(s, s.restarts + 1)) {
        ++s.restarts;
        s.exit_code = -1;
        s.crashed = false;
        log.warn("service restarted", {{"service", s.name}, {"pid", static_cast<long>(s.pid)}, {"restart", s.restarts},
                                       {"max_restarts", s.restart.max_restarts}, {"exit_code", previous}});
      } else {
        s.exit_code = 127;  // counts as a failed service below
      }
    }
    bool done = false;
    for (const auto& s : services) {
      if (s.running || s.restart_pending) continue;
      if (s.name == wait_for || wait_for.empty() || s.exit_code != 0) done = true;
      if (s.name == wait_for) rc = s.exit_code;
      else if (s.exit_code != 0 && rc == 0) rc = s.exit_code;
    }
    if (done) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  stopping = true;
  const bool signalled = g_signal != 0;
  const bool waited_exited = std::any_of(services.begin(), services.end(), [&](const Service& s) {
    return s.name == wait_for && !s.running && !s.restart_pending;
  });
  if (signalled) log.info("stopping on signal", {{"signal", static_cast<int>(g_signal)}});
  auto isGateway = [](const Service& s) { return s.name.rfind("gateway", 0) == 0; };
  // Two steps: the topside (the requesters) first, the gateways last.
  for (const bool gateways : {false, true}) {
    for (auto& s : services) {
      s.restart_pending = false;
      if (s.running && isGateway(s) == gateways) ::kill(s.pid, SIGTERM);
    }
    auto step_running = [&]() {
      return std::any_of(services.begin(), services.end(),
                         [&](const Service& s) { return s.running && isGateway(s) == gateways; });
    };
    const auto deadline = Clock::now() + std::chrono::milliseconds(static_cast<long>(stop_timeout_s * 1000));
    while (step_running() && Clock::now() < deadline) {
      reap(false);
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    for (auto& s : services) {
      if (s.running && isGateway(s) == gateways) {
        log.warn("service did not stop, killing", {{"service", s.name}});
        ::kill(s.pid, SIGKILL);
      }
    }
    if (gateways) reap(true);
  }
  // Codes of the services that ended during the stop (e.g. 3: stopped).
  for (const auto& s : services) {
    if (!signalled || waited_exited) break;
    if (!wait_for.empty() && s.name == wait_for) {
      rc = s.exit_code > 128 ? undertow::dds::exit_code::kStopped : s.exit_code;
    } else if (wait_for.empty() && rc == 0 && s.exit_code > 0) {
      rc = s.exit_code;
    }
  }
  log.info("launcher done", {{"exit_code", rc}});
  return rc;
}
