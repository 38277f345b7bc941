#include "undertow/dds_runtime/service.hpp"

#include "undertow/config/environment.hpp"

#include <csignal>
#include <cstdlib>
#include <iostream>
#include <pthread.h>

namespace undertow::dds {

std::optional<CommandLine> parseCommandLine(int argc, char** argv, const ServiceInfo& info) {
  CommandLine cl;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&](const char* opt) -> std::string {
      if (i + 1 >= argc) throw std::invalid_argument(std::string("option ") + opt + " needs a value");
      return argv[++i];
    };
    if (a == "--help" || a == "-h") {
      std::cout << "usage: undertow_" << info.name << " --config FILE [--domain N] [--log-level L]\n\n"
                << info.description << "\n\n"
                << "  --config FILE     service YAML config (see config/services/" << info.name << ".yaml)\n"
                << "  --domain N        DDS domain id (overrides env UNDERTOW_DDS_DOMAIN and dds.domain_id)\n"
                << "  --log-level L     debug | info | warn | error (overrides log_level)\n"
                << "  --help            this text\n\n"
                << "Exit codes: 0 clean shutdown (SIGINT/SIGTERM), 2 bad command line/config/QoS file, 1 failure.\n";
      return std::nullopt;
    } else if (a == "--config") {
      cl.config_path = value("--config");
    } else if (a == "--domain") {
      const std::string v = value("--domain");
      char* end = nullptr;
      const long d = std::strtol(v.c_str(), &end, 10);
      if (end == v.c_str() || *end != '\0' || d < 0 || d > 232) {
        throw std::invalid_argument("--domain: expected an integer in [0, 232], got '" + v + "'");
      }
      cl.domain_id = static_cast<int>(d);
    } else if (a == "--log-level") {
      cl.log_level = value("--log-level");
    } else {
      throw std::invalid_argument("unknown option '" + a + "' (see --help)");
    }
  }
  if (cl.config_path.empty()) throw std::invalid_argument("--config FILE is required (see --help)");
  return cl;
}

namespace {

void readSecuritySettings(const config::Node& dds, DdsSettings::Security& sec) {
  if (dds.has("security")) {
    const config::Node n = dds.child("security");
    n.rejectUnknownKeys({"enabled", "dir", "identity", "identity_ca", "certificate", "private_key", "permissions_ca",
                         "governance", "permissions"});
    sec.enabled = n.get<bool>("enabled", false);
    if (const std::string d = n.get<std::string>("dir", ""); !d.empty()) sec.dir = n.resolvePath(d);
    sec.identity = n.get<std::string>("identity", "");
    auto file = [&](const char* key, std::string& out) {
      if (const std::string f = n.get<std::string>(key, ""); !f.empty()) out = n.resolvePath(f);
      if (sec.enabled && out.empty() && sec.dir.empty()) n.fail(key, "a file path (or security.dir)");
    };
    file("identity_ca", sec.files.identity_ca);
    file("certificate", sec.files.certificate);
    file("private_key", sec.files.private_key);
    file("permissions_ca", sec.files.permissions_ca);
    file("governance", sec.files.governance);
    file("permissions", sec.files.permissions);
  }
  if (const char* env = undertow::config::envValue("UNDERTOW_DDS_SECURITY"); env != nullptr && *env != '\0') {
    const std::string v = env;
    if (v == "on" || v == "1" || v == "true") {
      sec.enabled = true;
    } else if (v == "off" || v == "0" || v == "false") {
      sec.enabled = false;
    } else {
      throw config::ConfigError("environment", "UNDERTOW_DDS_SECURITY", "on or off, got '" + v + "'");
    }
  }
  if (const char* env = undertow::config::envValue("UNDERTOW_DDS_SECURITY_DIR"); env != nullptr && *env != '\0') {
    const char* sw = undertow::config::envValue("UNDERTOW_DDS_SECURITY");
    if (sw == nullptr || *sw == '\0') sec.enabled = true;  // the dir switches it on unless explicitly off
    sec.dir = env;
    sec.files = SecurityOptions{};
  }
  if (sec.enabled && sec.dir.empty()) {
    const SecurityOptions& f = sec.files;
    for (const std::string* p : {&f.identity_ca, &f.certificate, &f.private_key, &f.permissions_ca, &f.governance,
                                 &f.permissions}) {
      if (p->empty()) {
        throw config::ConfigError(dds.file(), "dds.security",
                                  "security.dir or all six security files when security is enabled (env UNDERTOW_DDS_SECURITY=on)");
      }
    }
  }
}

}  // namespace

DdsSettings readDdsSettings(const config::Node& root, const CommandLine& cli) {
  DdsSettings s;
  const config::Node dds = root.child("dds");
  dds.rejectUnknownKeys({"domain_id", "qos_file", "participant_profile", "participant_file", "shared_memory", "heartbeat_period_ms",
                          "max_initial_peers", "thread_priority", "security"});
  s.domain_id = dds.get<int>("domain_id", 0);
  if (s.domain_id < 0 || s.domain_id > 232) dds.fail("domain_id", "an integer in [0, 232]");
  s.qos_file = dds.resolvePath(dds.get<std::string>("qos_file"));
  s.participant_profile = dds.get<std::string>("participant_profile", "");
  if (const std::string f = dds.get<std::string>("participant_file", ""); !f.empty()) s.participant_file = dds.resolvePath(f);
  if (!s.participant_file.empty() && s.participant_profile.empty()) {
    dds.fail("participant_profile", "a profile name in participant_file '" + s.participant_file + "'");
  }
  const char* env_file = undertow::config::envValue("UNDERTOW_DDS_PARTICIPANT_FILE");
  const char* env_profile = undertow::config::envValue("UNDERTOW_DDS_PARTICIPANT_PROFILE");
  if (env_file != nullptr && *env_file != '\0' && env_profile != nullptr && *env_profile != '\0') {
    s.participant_file = env_file;
    s.participant_profile = env_profile;
  }
  s.heartbeat_period_ms = dds.get<int>("heartbeat_period_ms", 200);
  if (s.heartbeat_period_ms <= 0 || s.heartbeat_period_ms > 10000) dds.fail("heartbeat_period_ms", "an integer in [1, 10000]");
  s.max_initial_peers = dds.get<int>("max_initial_peers", 32);
  if (s.max_initial_peers < 1 || s.max_initial_peers > 120) dds.fail("max_initial_peers", "an integer in [1, 120]");
  if (const auto d = config::envInteger("UNDERTOW_DDS_DOMAIN", 0, 232)) s.domain_id = static_cast<int>(*d);
  if (cli.domain_id) s.domain_id = *cli.domain_id;
  if (const auto v = config::envInteger("UNDERTOW_DDS_HEARTBEAT_PERIOD_MS", 1, 10000)) s.heartbeat_period_ms = static_cast<int>(*v);
  s.thread_priority = dds.get<int>("thread_priority", 0);
  if (s.thread_priority < 0 || s.thread_priority > 99) dds.fail("thread_priority", "0 (inherit) or a SCHED_FIFO priority 1 .. 99");
  if (const auto v = config::envInteger("UNDERTOW_DDS_THREAD_PRIORITY", 0, 99)) s.thread_priority = static_cast<int>(*v);
  s.shared_memory = dds.get<bool>("shared_memory", true);
  if (const auto v = config::envInteger("UNDERTOW_DDS_SHARED_MEMORY", 0, 1)) s.shared_memory = *v == 1;
  readSecuritySettings(dds, s.security);
  return s;
}

RuntimeOptions runtimeOptions(const std::string& service, const DdsSettings& dds) {
  RuntimeOptions o;
  o.service = service;
  o.domain_id = dds.domain_id;
  o.qos_file = dds.qos_file;
  o.participant_profile = dds.participant_profile;
  o.participant_file = dds.participant_file;
  o.shared_memory = dds.shared_memory;
  o.max_initial_peers = dds.max_initial_peers;
  o.thread_priority = dds.thread_priority;
  if (dds.security.enabled) {
    const auto& sec = dds.security;
    SecurityOptions derived;
    if (!sec.dir.empty()) derived = securityFromDir(sec.dir, sec.identity.empty() ? service : sec.identity);
    auto pick = [](const std::string& explicit_file, const std::string& from_dir) {
      return explicit_file.empty() ? from_dir : explicit_file;
    };
    o.security.enabled = true;
    o.security.identity_ca = pick(sec.files.identity_ca, derived.identity_ca);
    o.security.certificate = pick(sec.files.certificate, derived.certificate);
    o.security.private_key = pick(sec.files.private_key, derived.private_key);
    o.security.permissions_ca = pick(sec.files.permissions_ca, derived.permissions_ca);
    o.security.governance = pick(sec.files.governance, derived.governance);
    o.security.permissions = pick(sec.files.permissions, derived.permissions);
  }
  return o;
}

ShutdownSignals::ShutdownSignals() {
  sigset_t set;
  sigemptyset(&set);
  sigaddset(&set, SIGINT);
  sigaddset(&set, SIGTERM);
  pthread_sigmask(SIG_BLOCK, &set, nullptr);
  thread_ = std::thread([this, set] {
    while (!stop_thread_.load()) {
      timespec ts{0, 100 * 1000 * 1000};
      const int sig = sigtimedwait(&set, nullptr, &ts);
      if (sig > 0) {
        signal_ = sig;
        request(sig);
      }
    }
  });
}

ShutdownSignals::~ShutdownSignals() {
  stop_thread_ = true;
  if (thread_.joinable()) thread_.join();
}

void ShutdownSignals::request(int signal) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    requested_ = true;
  }
  cv_.notify_all();
  std::lock_guard<std::mutex> lock(hook_mutex_);
  if (hook_ && !hook_ran_) {
    hook_ran_ = true;
    hook_(signal);
  }
}

void ShutdownSignals::onRequest(std::function<void(int)> hook) {
  std::lock_guard<std::mutex> lock(hook_mutex_);
  hook_ = std::move(hook);
  if (hook_ && requested_.load() && !hook_ran_) {
    hook_ran_ = true;
    hook_(signal_.load());
  }
}

bool ShutdownSignals::waitFor(std::chrono::milliseconds timeout) const {
  std::unique_lock<std::mutex> lock(mutex_);
  return cv_.wait_for(lock, timeout, [this] { return requested_.load(); });
}

int runService(int argc, char** argv, const ServiceInfo& info, const std::function<int(ServiceContext&)>& body) {
  Logger log(info.name);
  CommandLine cli;
  try {
    auto parsed = parseCommandLine(argc, argv, info);
    if (!parsed) return 0;
    cli = *parsed;
  } catch (const std::exception& e) {
    log.error("bad command line", {{"error", e.what()}});
    std::cerr << "undertow_" << info.name << ": " << e.what() << "\n";
    return 2;
  }
  ShutdownSignals shutdown;
  try {
    config::Node root = config::Node::loadFile(cli.config_path);
    // A typo at the top level (e.g. `metricz:`) would otherwise be ignored silently.
    const std::string own_section = info.name + "_service";
    root.rejectUnknownKeys({"log_level", "dds", "metrics", own_section.c_str()});
    const std::string level = cli.log_level ? *cli.log_level : root.get<std::string>("log_level", "info");
    try {
      log.setMinLevel(parseLogLevel(level));
    } catch (const std::invalid_argument&) {
      root.fail("log_level", "one of debug, info, warn, error");
    }
    ServiceContext ctx{info, root, readDdsSettings(root, cli), log, shutdown, {}};
    log.info("starting", {{"config", cli.config_path}, {"domain", ctx.dds.domain_id}, {"qos_file", ctx.dds.qos_file},
                          {"security", ctx.dds.security.enabled ? "on" : "off"}});
    const int rc = body(ctx);
    log.info("stopped", {{"exit_code", rc}, {"signal", shutdown.signal()}});
    return rc;
  } catch (const config::ConfigError& e) {
    log.error("invalid configuration", {{"error", e.what()}});
    return 2;
  } catch (const QosError& e) {
    log.error("invalid DDS QoS profile", {{"error", e.what()}});
    return 2;
  } catch (const SecurityError& e) {
    log.error("invalid DDS security configuration", {{"error", e.what()}});
    return 2;
  } catch (const std::exception& e) {
    log.error("failed", {{"error", e.what()}});
    return 1;
  }
}

}  // namespace undertow::dds
