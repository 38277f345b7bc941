#pragma once
// Launcher runs for the crash-and-resume tests (resume_dds_test.cpp,
// refinement_dds_test.cpp): a reduced campaign, the five services under the
// launcher on a localhost UDP-only participant with a state directory and
// restart on crash, and the report to compare.

#include <signal.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <functional>
#include <memory>
#include <regex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "child_process.hpp"
#include "dds_test_support.hpp"
#include "trial_samples.hpp"
#include "undertow/dds_runtime/heartbeat.hpp"
#include "undertow/dds_runtime/runtime.hpp"
#include "undertow/dds_runtime/topics.hpp"

namespace undertow::dds::test {

namespace launch_detail {
using Clock = std::chrono::steady_clock;
namespace fs = std::filesystem;
using namespace std::chrono_literals;
inline const std::string kServicesBin = UNDERTOW_SERVICES_BIN_DIR;
}  // namespace launch_detail
using namespace std::chrono_literals;

inline std::string readFile(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

inline std::size_t count(const std::string& text, const std::string& what) {
  std::size_t n = 0;
  for (auto at = text.find(what); at != std::string::npos; at = text.find(what, at + what.size())) ++n;
  return n;
}

inline std::string tail(const std::string& s, std::size_t n = 8000) { return s.substr(s.size() > n ? s.size() - n : 0); }

/// The text of "key": <value> in report.json up to the end of its line.
inline std::string jsonLine(const std::string& json, const std::string& key) {
  const auto at = json.find("\"" + key + "\":");
  if (at == std::string::npos) return "";
  return json.substr(at, json.find('\n', at) - at);
}

/// A reduced campaign: paper.yaml with `iterations` ILC trials per motion
/// (mean of the last 3) and `extra` appended (e.g. a refinement: block),
/// written next to the work directory.
inline std::string reducedCampaign(const std::string& dir, int iterations, const std::string& extra = "") {
  std::string text = readFile(sourceDir() + "/config/campaign/paper.yaml");
  text = std::regex_replace(text, std::regex("iterations: 15"), "iterations: " + std::to_string(iterations));
  text = std::regex_replace(text, std::regex("average_last: 5"), "average_last: 3");
  text = std::regex_replace(text, std::regex("gateway_config: \\.\\./gateway/gateway.yaml"),
                            "gateway_config: " + sourceDir() + "/config/gateway/gateway.yaml");
  text = std::regex_replace(text, std::regex("model: \\.\\./arm/"), "model: " + sourceDir() + "/config/arm/");
  const std::string path = dir + "/campaign.yaml";
  std::ofstream(path) << text << extra;
  return path;
}

/// A copy of the gateway service config (absolute paths) in `dir` as
/// `<stem>.yaml`, its core config `<stem>_core.yaml` = config/gateway/gateway.yaml
/// with each (regex, replacement) of `core_edits` applied.
inline std::string gatewayVariant(const std::string& dir, const std::string& stem,
                                  const std::vector<std::pair<std::string, std::string>>& core_edits,
                                  const std::string& joint_state_rate_hz = "0") {
  std::string core = readFile(sourceDir() + "/config/gateway/gateway.yaml");
  for (const auto& [re, with] : core_edits) core = std::regex_replace(core, std::regex(re), with);
  core = std::regex_replace(core, std::regex("plant_config: \\.\\./arm/"), "plant_config: " + sourceDir() + "/config/arm/");
  std::ofstream(dir + "/" + stem + "_core.yaml") << core;
  std::string svc = readFile(sourceDir() + "/config/services/gateway.yaml");
  svc = std::regex_replace(svc, std::regex("qos_file: \\.\\./dds/"), "qos_file: " + sourceDir() + "/config/dds/");
  svc = std::regex_replace(svc, std::regex("core_config: \\.\\./gateway/gateway.yaml"), "core_config: " + dir + "/" + stem + "_core.yaml");
  svc = std::regex_replace(svc, std::regex("arm_model: \\.\\./arm/"), "arm_model: " + sourceDir() + "/config/arm/");
  svc = std::regex_replace(svc, std::regex("joint_state_rate_hz: [0-9.]+"), "joint_state_rate_hz: " + joint_state_rate_hz);
  std::ofstream(dir + "/" + stem + ".yaml") << svc;
  return dir + "/" + stem + ".yaml";
}

/// The gateway service config with the MuJoCo backend's sensor noise off
/// (encoder noise 0, no current noise): trials then depend only on their
/// request, whatever ran before, so a trial re-executed after a kill gives
/// the identical result with any gateway.
inline std::string noiseFreeGateway(const std::string& dir) {
  return gatewayVariant(dir, "gateway", {{"noise_counts: [0-9.]+", "noise_counts: 0.0"},
                                         {"current_noise:\\n      enabled: true", "current_noise:\n      enabled: false"}});
}

/// The gateway service config on the real-time clock (a trial takes its
/// duration, so it can be interrupted mid-trial), noise as configured, joint
/// state at 50 Hz during trials.
inline std::string realtimeGateway(const std::string& dir) {
  return gatewayVariant(dir, "gateway_rt", {{"clock: fast", "clock: realtime"}}, "50");
}

inline std::string profile(const std::string& dir, const std::string& restart = "{policy: on-crash, max_restarts: 3, backoff_ms: 100}",
                    const std::string& gateway_config = "") {
  const std::string cfg = sourceDir() + "/config/services/";
  std::ostringstream p;
  p << "deployment: test\ndomain_id: 0\nwait_for: supervisor\nstop_timeout_s: 5\nrestart: " << restart << "\n"
    << "env: {UNDERTOW_TEST_MARKER: resume}\nservices:\n";
  for (const std::string s : {"gateway", "synthesis", "planner", "learning", "supervisor"})
    p << "  - {name: " << s << ", config: " << (s == "gateway" && !gateway_config.empty() ? gateway_config : cfg + s + ".yaml")
      << "}\n";
  const std::string path = dir + "/profile.yaml";
  std::ofstream(path) << p.str();
  return path;
}

/// A localhost participant without shared memory (UDPv4 on 127.0.0.1 only,
/// unicast discovery), like the tether profiles of the vehicle/topside
/// deployment. Fast DDS 2.9's shared-memory transport can lose a restarted
/// process's traffic for good after a kill -9 (the dead process's port is a
/// "zombie" that the newcomer reuses; fixed upstream after 2.9), which the
/// default localhost participant would expose here.
inline std::string udpOnlyParticipant(const std::string& dir) {
  const std::string path = dir + "/participant_udp.xml";
  std::ofstream(path) << R"(<?xml version="1.0" encoding="UTF-8" ?>
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>localhost_udp</transport_id>
        <type>UDPv4</type>
        <sendBufferSize>4194304</sendBufferSize>
        <receiveBufferSize>4194304</receiveBufferSize>
        <maxInitialPeersRange>32</maxInitialPeersRange>
        <interfaceWhiteList><address>127.0.0.1</address></interfaceWhiteList>
      </transport_descriptor>
    </transport_descriptors>
    <participant profile_name="localhost_udp_only">
      <rtps>
        <useBuiltinTransports>false</useBuiltinTransports>
        <userTransports><transport_id>localhost_udp</transport_id></userTransports>
        <defaultUnicastLocatorList>
          <locator><udpv4><address>127.0.0.1</address></udpv4></locator>
        </defaultUnicastLocatorList>
        <builtin>
          <discovery_config>
            <leaseDuration><sec>3</sec></leaseDuration>
            <leaseAnnouncement><sec>1</sec></leaseAnnouncement>
            <initialAnnouncements><count>10</count><period><sec>0</sec><nanosec>100000000</nanosec></period></initialAnnouncements>
          </discovery_config>
          <metatrafficUnicastLocatorList>
            <locator><udpv4><address>127.0.0.1</address></udpv4></locator>
          </metatrafficUnicastLocatorList>
          <initialPeersList>
            <locator><udpv4><address>127.0.0.1</address></udpv4></locator>
          </initialPeersList>
        </builtin>
      </rtps>
    </participant>
  </profiles>
</dds>
)";
  return path;
}

/// One launcher run in its own work directory.
struct LaunchRun {
  std::string work;
  std::unique_ptr<ChildProcess> launcher;

  /// gateway: "" = the configured one (noise on), "noise-free" (noiseFreeGateway), "realtime" (realtimeGateway).
  /// arm: "" = the default arm; a name: the campaign's arm_name and the gateway's (a copy of the configured one).
  LaunchRun(const std::string& name, int domain_id, int iterations, bool noise = true, const std::string& campaign_extra = "",
            const std::string& gateway = "", const std::string& arm = "")
      : domain(domain_id) {
    work = ::testing::TempDir() + "/resume_" + name;
    launch_detail::fs::remove_all(work);
    launch_detail::fs::create_directories(work);
    std::string gw = gateway == "realtime" ? realtimeGateway(work) : noise ? "" : noiseFreeGateway(work);
    if (!arm.empty()) {
      if (gw.empty()) gw = gatewayVariant(work, "gateway", {}, "0");
      std::string text = readFile(gw);
      text = std::regex_replace(text, std::regex("gateway_service:\n"), "gateway_service:\n  arm_name: " + arm + "\n");
      std::ofstream(gw) << text;
    }
    const std::string extra = arm.empty() ? campaign_extra : "  arm_name: " + arm + "\n" + campaign_extra;
    const std::string p = profile(work, "{policy: on-crash, max_restarts: 3, backoff_ms: 100}", gw);
    std::vector<std::string> args{"--profile", p, "--domain", std::to_string(domain), "--campaign",
                                  reducedCampaign(work, iterations, extra), "--out", work + "/out", "--state-dir",
                                  work + "/state", "--participant-file", udpOnlyParticipant(work),
                                  "--participant-profile", "localhost_udp_only"};
    launcher = std::make_unique<ChildProcess>(launch_detail::kServicesBin + "/launcher/undertow_launch", args, work + "/launch.log");
  }
  /// Never leaves a service behind: SIGTERM to the launcher (it stops its
  /// services), then SIGKILL to every service pid it logged and to itself.
  ~LaunchRun() {
    if (exit_code >= 0) return;
    launcher->signal(SIGTERM);
    if (wait(15s) >= 0) return;
    // Still there: SIGKILL each service of this run that is still alive
    // (its command line names this run's domain; a pid is never reused
    // for another process while that check holds).
    const std::string text = log();
    const std::regex re("msg=\"service (started|restarted)\" service=[a-z]+ pid=([0-9]+)");
    for (auto it = std::sregex_iterator(text.begin(), text.end(), re); it != std::sregex_iterator(); ++it) {
      const std::string pid = (*it)[2];
      std::string cmdline = readFile("/proc/" + pid + "/cmdline");
      std::replace(cmdline.begin(), cmdline.end(), '\0', ' ');
      if (cmdline.find("undertow_") != std::string::npos && cmdline.find("--domain " + std::to_string(domain) + " ") != std::string::npos)
        ::kill(static_cast<pid_t>(std::stol(pid)), SIGKILL);
    }
  }
  /// The launcher's exit code, -1 while it runs (waits up to `timeout`).
  int wait(std::chrono::milliseconds timeout) {
    if (exit_code < 0) exit_code = launcher->wait(timeout);
    return exit_code;
  }
  int exit_code = -1;
  int domain = 0;
  std::string log() const { return launcher->output(); }
  /// The newest pid the launcher started for `service` (-1 if none yet).
  pid_t pid(const std::string& service) const {
    const std::string text = log();
    const std::regex re("msg=\"service (started|restarted)\" service=" + service + " pid=([0-9]+)");
    pid_t pid = -1;
    for (auto it = std::sregex_iterator(text.begin(), text.end(), re); it != std::sregex_iterator(); ++it)
      pid = static_cast<pid_t>(std::stol((*it)[2]));
    return pid;
  }
  bool waitFor(const std::function<bool(const std::string&)>& pred, std::chrono::milliseconds timeout) const {
    const auto end = launch_detail::Clock::now() + timeout;
    while (launch_detail::Clock::now() < end) {
      if (pred(log())) return true;
      std::this_thread::sleep_for(5ms);
    }
    return false;
  }
  std::string report() const { return readFile(work + "/out/report.json"); }
};

/// A real-time gateway process alone on `domain` (serving `arm`, "" = the
/// configured one), and a test client that sends it trials (for any arm) and
/// beats as "learning" (its watchdog sees a live topside).
struct RealtimeGatewayBench {
  undertow::test::TempDir dir{"undertow-rt-gateway"};
  ChildProcess gw;
  Runtime client;
  Writer<idl::TrialRequest>& requests;
  Reader<idl::TrialResult>& results;
  HeartbeatPublisher beats;

  static std::string config(const std::string& dir, const std::string& arm) {
    const std::string path = realtimeGateway(dir);
    if (arm.empty()) return path;
    const std::string text =
        std::regex_replace(readFile(path), std::regex("  arm_name: [a-z0-9_-]+"), "  arm_name: " + arm);
    std::ofstream(path) << text;
    return path;
  }
  explicit RealtimeGatewayBench(int domain, const std::string& arm = "")
      : gw(launch_detail::kServicesBin + "/gateway/undertow_gateway",
           {"--config", config(dir.path(), arm), "--domain", std::to_string(domain)}, dir.path() + "/gateway.log"),
        client(clientOptions(domain)),
        requests(client.makeWriter<idl::TrialRequest>(topics::kTrialRequest, topics::kProfileTrial)),
        results(client.makeReader<idl::TrialResult>(topics::kTrialResult, topics::kProfileTrial)),
        beats(client, "learning", std::chrono::milliseconds(50)) {
    beats.setState(idl::HEALTH_OK, idl::ACTIVITY_IDLE, "test");
  }
  /// The gateway matched (and has seen a few beats).
  bool ready() {
    if (!requests.waitForReaders(1, std::chrono::seconds(20))) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
    return true;
  }
  /// Sends a hold of `samples` periods (1 ms each) as trial `id`.
  bool sendHold(unsigned long long id, uint32_t samples) {
    idl::TrialRequest r = holdRequest(id);
    r.reference_q_rad(constant(3, samples, {0.0, 0.3, -0.5}));
    r.reference_qd_rad_s(constant(3, samples, {0, 0, 0}));
    r.feedforward_A(constant(3, samples, {0, 0, 0}));
    return requests.write(r);
  }
};

}  // namespace undertow::dds::test
