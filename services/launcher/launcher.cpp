// undertow_launch: starts the services of a deployment profile (deploy/*.yaml)
// as separate processes, waits for the one named `wait_for` to exit (or for
// SIGINT/SIGTERM), then stops the others with SIGTERM (SIGKILL after
// stop_timeout_s) and exits with the waited service's exit code.
//
//   undertow_launch --profile deploy/local.yaml [--domain N] [--bin-dir DIR] [--only a,b]
//                   [--campaign FILE] [--out DIR] [--linger S] [--metrics-port-base B]
// --campaign sets UNDERTOW_CAMPAIGN_CONFIG (every service runs that experiment
// instead of its YAML's campaign_config); --out sets UNDERTOW_OUT_DIR (the
// supervisor's report directory); --linger sets UNDERTOW_LINGER_S (the
// supervisor stays up S seconds after the campaign, so the services' metrics
// can still be scraped); --metrics-port-base sets UNDERTOW_METRICS_PORT_BASE
// (service i of gateway, learning, synthesis, planner, supervisor serves its
// metrics on B + i; 0 = ephemeral ports; see service_metrics.hpp);
// --security-dir sets UNDERTOW_DDS_SECURITY_DIR (DDS-Security on, every
// service's certificate, key and documents from that PKI directory, named
// after the service: deploy/security/README.md); the profile key security_dir
// (relative to the profile) does the same unless a directory was given;
// --no-security sets UNDERTOW_DDS_SECURITY=off (wins over both).
//
// Profile:
//   deployment: local
//   domain_id: 42                 # passed to every service as --domain (--domain overrides)
//   wait_for: supervisor          # "" = run until a signal
//   stop_timeout_s: 5
//   security_dir: /etc/undertow/pki   # optional: DDS-Security on (deploy/security/README.md)
//   services:
//     - {name: gateway, config: ../config/services/gateway.yaml}   # relative to the profile
// Executables: <bin-dir>/<name>/undertow_<name> (default: this build's services/).

#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <chrono>
#include <iostream>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "undertow/config/node.hpp"
#include "undertow/dds_runtime/log.hpp"

extern char** environ;

namespace {

volatile sig_atomic_t g_signal = 0;
void onSignal(int s) { g_signal = s; }

struct Service {
  std::string name, config;
  pid_t pid = -1;
  bool running = false;
  int exit_code = -1;
};

int usage(int rc) {
  std::cout << "usage: undertow_launch --profile FILE [--domain N] [--bin-dir DIR] [--only a,b,...]\n"
               "                       [--campaign FILE] [--out DIR] [--linger S] [--metrics-port-base B]\n"
               "                       [--security-dir PKI_DIR | --no-security]\n"
               "Starts the services of a deployment profile as separate processes (see deploy/README.md).\n";
  return rc;
}

}  // namespace

int main(int argc, char** argv) {
  undertow::dds::Logger log("launcher");
  std::string profile, bin_dir = UNDERTOW_SERVICES_BIN_DIR, only;
  int domain = -1;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--help" || a == "-h") return usage(0);
    if (a == "--no-security") {  // overrides --security-dir and the profile's security_dir
      ::setenv("UNDERTOW_DDS_SECURITY", "off", 1);
      continue;
    }
    if (i + 1 >= argc) return usage(2);
    if (a == "--profile") profile = argv[++i];
    else if (a == "--domain") domain = std::atoi(argv[++i]);
    else if (a == "--bin-dir") bin_dir = argv[++i];
    else if (a == "--only") only = argv[++i];
    else if (a == "--campaign") ::setenv("UNDERTOW_CAMPAIGN_CONFIG", argv[++i], 1);
    else if (a == "--out") ::setenv("UNDERTOW_OUT_DIR", argv[++i], 1);
    else if (a == "--linger") ::setenv("UNDERTOW_LINGER_S", argv[++i], 1);
    else if (a == "--metrics-port-base") ::setenv("UNDERTOW_METRICS_PORT_BASE", argv[++i], 1);
    else if (a == "--security-dir") ::setenv("UNDERTOW_DDS_SECURITY_DIR", argv[++i], 1);
    else return usage(2);
  }
  if (profile.empty()) return usage(2);

  std::vector<Service> services;
  std::string wait_for;
  double stop_timeout_s = 5;
  try {
    const auto root = undertow::config::Node::loadFile(profile);
    root.rejectUnknownKeys({"deployment", "domain_id", "wait_for", "stop_timeout_s", "services", "security_dir"});
    // security_dir (relative to the profile): DDS-Security on for every service
    // unless --security-dir / env UNDERTOW_DDS_SECURITY_DIR already chose a directory.
    if (const std::string d = root.get<std::string>("security_dir", ""); !d.empty()) {
      const char* env = std::getenv("UNDERTOW_DDS_SECURITY_DIR");
      if (env == nullptr || *env == '\0') ::setenv("UNDERTOW_DDS_SECURITY_DIR", root.resolvePath(d).c_str(), 1);
    }
    if (domain < 0) domain = root.get<int>("domain_id", 0);
    wait_for = root.get<std::string>("wait_for", "");
    stop_timeout_s = root.get<double>("stop_timeout_s", 5.0);
    std::set<std::string> selected;
    std::stringstream ss(only);
    for (std::string s; std::getline(ss, s, ',');) selected.insert(s);
    const auto list = root.child("services");
    for (std::size_t i = 0; i < list.size(); ++i) {
      const auto s = list.at(i);
      s.rejectUnknownKeys({"name", "config"});
      Service svc{s.get<std::string>("name"), s.resolvePath(s.get<std::string>("config"))};
      if (selected.empty() || selected.count(svc.name)) services.push_back(svc);
    }
  } catch (const undertow::config::ConfigError& e) {
    log.error("invalid deployment profile", {{"error", e.what()}});
    return 2;
  }
  if (!wait_for.empty() && std::none_of(services.begin(), services.end(), [&](const Service& s) { return s.name == wait_for; })) {
    wait_for.clear();
  }

  struct sigaction sa {};
  sa.sa_handler = onSignal;
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);

  for (auto& s : services) {
    const std::string exe = bin_dir + "/" + s.name + "/undertow_" + s.name;
    std::vector<std::string> args{exe, "--config", s.config, "--domain", std::to_string(domain)};
    std::vector<char*> av;
    for (auto& a : args) av.push_back(a.data());
    av.push_back(nullptr);
    if (posix_spawn(&s.pid, exe.c_str(), nullptr, nullptr, av.data(), environ) != 0) {
      log.error("cannot start service", {{"service", s.name}, {"exe", exe}});
      g_signal = SIGTERM;
      break;
    }
    s.running = true;
    log.info("service started", {{"service", s.name}, {"pid", static_cast<long>(s.pid)}, {"domain", domain},
                                 {"config", s.config}});
  }

  int rc = 0;
  auto reap = [&](bool block) {
    for (auto& s : services) {
      if (!s.running) continue;
      int st = 0;
      if (::waitpid(s.pid, &st, block ? 0 : WNOHANG) == s.pid) {
        s.running = false;
        s.exit_code = WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
        log.info("service exited", {{"service", s.name}, {"exit_code", s.exit_code}});
      }
    }
  };
  for (;;) {
    reap(false);
    if (g_signal) break;
    bool done = false;
    for (const auto& s : services) {
      if (!s.running && (s.name == wait_for || wait_for.empty() || s.exit_code != 0)) done = true;
      if (!s.running && s.name == wait_for) rc = s.exit_code;
      else if (!s.running && s.exit_code != 0 && rc == 0) rc = s.exit_code;
    }
    if (done) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  for (auto& s : services) {
    if (s.running) ::kill(s.pid, SIGTERM);
  }
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(static_cast<long>(stop_timeout_s * 1000));
  while (std::any_of(services.begin(), services.end(), [](const Service& s) { return s.running; }) &&
         std::chrono::steady_clock::now() < deadline) {
    reap(false);
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  for (auto& s : services) {
    if (s.running) {
      log.warn("service did not stop, killing", {{"service", s.name}});
      ::kill(s.pid, SIGKILL);
    }
  }
  reap(true);
  if (g_signal && rc == 0) rc = 0;
  log.info("launcher done", {{"exit_code", rc}});
  return rc;
}
