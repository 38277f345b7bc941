// A safe stop on every exit path (docs/operations.md "Stopping"): SIGTERM to
// the launcher, to the supervisor or to the gateway while a real-time trial
// runs puts the arm in the safe hold (the gateway's own timestamps: the first
// hold command against the time the signal was sent; target 250 ms), no
// service needs SIGKILL, and the exit codes say what happened
// (exit_codes.hpp: 3 stopped, 1 failed; a failed campaign's report.json
// names its typed reason). Domains 220..223 and 104 (SIGINT to the gateway).

#include <gtest/gtest.h>

#include <signal.h>

#include <chrono>
#include <cstdio>
#include <regex>
#include <string>

#include "child_process.hpp"
#include "dds_test_support.hpp"
#include "launch_run.hpp"
#include "trial_samples.hpp"
#include "undertow/dds_runtime/exit_codes.hpp"
#include "undertow/dds_runtime/heartbeat.hpp"
#include "undertow/dds_runtime/runtime.hpp"
#include "undertow/dds_runtime/topics.hpp"

namespace undertow::dds {
namespace {

using namespace std::chrono_literals;

long long unixNowNs() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::system_clock::now().time_since_epoch()).count();
}

/// hold_start_unix_ns of the gateway's "trial aborted on request: safe hold"
/// line (-1 if none) and the reason it logged.
long long holdStartNs(const std::string& log, std::string* reason = nullptr) {
  const std::regex re("msg=\"trial aborted on request: safe hold\"[^\\n]*reason=\"([^\"]*)\"[^\\n]*hold_start_unix_ns=([0-9]+)");
  std::smatch m;
  if (!std::regex_search(log, m, re)) return -1;
  if (reason != nullptr) *reason = m[1];
  return std::stoll(m[2]);
}

/// Waits until the first ILC trial has run `after` on the real-time gateway.
bool midTrial(test::LaunchRun& run, std::chrono::milliseconds after) {
  if (!run.waitFor([](const std::string& l) { return l.find("msg=\"trial started\"") != std::string::npos; }, 60s)) return false;
  std::this_thread::sleep_for(after);
  return true;
}

double reportLatency(const std::string& what, const std::string& log, long long sent_ns) {
  std::string reason;
  const long long hold = holdStartNs(log, &reason);
  if (hold < 0) return -1;
  const double ms = static_cast<double>(hold - sent_ns) * 1e-6;
  std::printf("[ figure ] %s: signal -> first hold command %.1f ms (reason: %s)\n", what.c_str(), ms, reason.c_str());
  return ms;
}

TEST(SafeStop, SigtermToTheLauncherMidTrialHoldsTheArmAndExitsStoppedWithoutSigkill) {
  test::LaunchRun run("safe_stop_launcher", 220, 2, true, "", "realtime");
  ASSERT_TRUE(midTrial(run, 700ms)) << test::tail(run.log());
  const long long sent = unixNowNs();
  run.launcher->signal(SIGTERM);
  EXPECT_EQ(run.wait(30s), exit_code::kStopped) << test::tail(run.log());
  const std::string log = run.log();
  const double ms = reportLatency("SIGTERM to the launcher", log, sent);
  ASSERT_GE(ms, 0) << test::tail(log);
  EXPECT_LE(ms, 250.0);
  EXPECT_NE(log.find("abort requested: campaign stop"), std::string::npos) << test::tail(log);
  EXPECT_EQ(log.find("service did not stop, killing"), std::string::npos) << test::tail(log);
  EXPECT_NE(log.find("msg=\"service exited\" service=supervisor"), std::string::npos);
  // The gateway is stopped last: after every topside service has exited.
  const auto gateway_exit = log.find("msg=\"service exited\" service=gateway");
  ASSERT_NE(gateway_exit, std::string::npos) << test::tail(log);
  for (const char* s : {"learning", "synthesis", "planner", "supervisor"}) {
    const auto at = log.find(std::string("msg=\"service exited\" service=") + s);
    EXPECT_LT(at, gateway_exit) << s;
  }
}

TEST(SafeStop, SigtermToTheSupervisorMidTrialHoldsTheArmAndTheLaunchEndsStopped) {
  test::LaunchRun run("safe_stop_supervisor", 221, 2, true, "", "realtime");
  ASSERT_TRUE(midTrial(run, 700ms)) << test::tail(run.log());
  const pid_t supervisor = run.pid("supervisor");
  ASSERT_GT(supervisor, 0);
  const long long sent = unixNowNs();
  ::kill(supervisor, SIGTERM);
  EXPECT_EQ(run.wait(30s), exit_code::kStopped) << test::tail(run.log());
  const std::string log = run.log();
  const double ms = reportLatency("SIGTERM to the supervisor", log, sent);
  ASSERT_GE(ms, 0) << test::tail(log);
  EXPECT_LE(ms, 250.0);
  EXPECT_NE(log.find("msg=\"service exited\" service=supervisor pid=" + std::to_string(supervisor) + " exit_code=3"),
            std::string::npos)
      << test::tail(log);
  EXPECT_EQ(log.find("service restarted"), std::string::npos) << "a stopped campaign is final";
  EXPECT_EQ(log.find("service did not stop, killing"), std::string::npos) << test::tail(log);
}

void signalToTheGatewayMidTrial(int domain, int sig, const std::string& name) {
  test::RealtimeGatewayBench bench(domain);
  test::ChildProcess& gw = bench.gw;
  ASSERT_TRUE(bench.ready()) << gw.output();
  ASSERT_TRUE(bench.sendHold(301, 3000));
  const auto until = std::chrono::steady_clock::now() + 20s;
  while (gw.output().find("msg=\"trial started\" trial_id=301") == std::string::npos && std::chrono::steady_clock::now() < until)
    std::this_thread::sleep_for(5ms);
  ASSERT_NE(gw.output().find("msg=\"trial started\" trial_id=301"), std::string::npos) << gw.output();
  std::this_thread::sleep_for(500ms);
  const long long sent = unixNowNs();
  gw.signal(sig);
  auto stopped = bench.results.takeIf([](const idl::TrialResult& x) { return x.trial_id() == 301; }, 20s);
  ASSERT_TRUE(stopped.has_value()) << gw.output();
  EXPECT_EQ(stopped->status(), idl::TRIAL_ABORTED);
  EXPECT_NE(stopped->reason().find("abort requested: shutdown (" + name + ")"), std::string::npos) << stopped->reason();
  EXPECT_LT(stopped->samples_completed(), 2000u);
  EXPECT_EQ(gw.wait(20s), exit_code::kStopped) << gw.output();  // a trial was interrupted
  const double ms = reportLatency(name + " to the gateway", gw.output(), sent);
  ASSERT_GE(ms, 0) << gw.output();
  EXPECT_LE(ms, 250.0);
}

TEST(SafeStop, SigtermToTheGatewayMidTrialHoldsTheArmAndExitsStopped) { signalToTheGatewayMidTrial(222, SIGTERM, "SIGTERM"); }

TEST(SafeStop, SigintToTheGatewayMidTrialHoldsTheArmAndExitsStopped) { signalToTheGatewayMidTrial(104, SIGINT, "SIGINT"); }

TEST(SafeStop, AFailedCampaignEndsTheLaunchWithExitCode1) {
  // The supervisor alone: the services it watches never appear, so the
  // campaign fails after its startup timeout (1 s here).
  undertow::test::TempDir dir("undertow-safe-stop");
  std::string sup = test::readFile(test::sourceDir() + "/config/services/supervisor.yaml");
  sup = std::regex_replace(sup, std::regex("startup_timeout_s: [0-9.]+"), "startup_timeout_s: 1");
  sup = std::regex_replace(sup, std::regex("qos_file: \\.\\./dds/"), "qos_file: " + test::sourceDir() + "/config/dds/");
  sup = std::regex_replace(sup, std::regex("campaign_config: \\.\\./campaign/"), "campaign_config: " + test::sourceDir() + "/config/campaign/");
  sup = std::regex_replace(sup, std::regex("enabled: true"), "enabled: false");
  std::ofstream(dir.path() + "/supervisor.yaml") << sup;
  std::ofstream(dir.path() + "/profile.yaml") << "deployment: test\nwait_for: supervisor\nstop_timeout_s: 5\n"
                                              << "restart: {policy: on-crash, max_restarts: 3, backoff_ms: 100}\n"
                                              << "services:\n  - {name: supervisor, config: " << dir.path() << "/supervisor.yaml}\n";
  test::ChildProcess launch(test::launch_detail::kServicesBin + "/launcher/undertow_launch",
                            {"--profile", dir.path() + "/profile.yaml", "--domain", "223", "--out", dir.path() + "/out"},
                            dir.path() + "/launch.log");
  EXPECT_EQ(launch.wait(60s), exit_code::kFailed) << launch.output();
  EXPECT_NE(launch.output().find("services not alive within startup_timeout_s"), std::string::npos) << launch.output();
  EXPECT_EQ(launch.output().find("service restarted"), std::string::npos) << "a failed campaign is final";
  // The report file names the typed reason too.
  const std::string report = test::readFile(dir.path() + "/out/report.json");
  EXPECT_NE(report.find("\"ok\": false"), std::string::npos) << report;
  EXPECT_NE(report.find("\"failure_kind\": \"startup\""), std::string::npos) << report;
  EXPECT_NE(report.find("\"failed_stage\": \"wait_services\""), std::string::npos) << report;
}

}  // namespace
}  // namespace undertow::dds
