// Crash and resume over DDS (docs/operations.md section 3): the launcher runs the five services on
// localhost (fast mode) with a state directory and restart on crash; the
// topside services are killed with SIGKILL at random points, in turn, and the
// campaign must finish with T_opt, every learning curve and every learned
// pattern (FNV-1a-64 digest of its doubles, report.json pattern_digest)
// identical to an uninterrupted run of the same (reduced) configuration.
// Also: a damaged state file is detected, reported naming the file, and not
// loaded; the launcher restarts a crashed gateway when it runs it alone.
//
// Random kill points: seeded (env UNDERTOW_RESUME_SEED, else the clock), the
// seed is printed. Resume times (kill -> the restarted process's first
// heartbeat; kill -> the campaign progressing again) are printed as a
// "resume figures" line, not asserted (no timed tests). Domains 170..179.

#include <gtest/gtest.h>
#include <signal.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <optional>
#include <map>
#include <mutex>
#include <random>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "child_process.hpp"
#include "launch_run.hpp"
#include "dds_test_support.hpp"
#include "undertow/dds_runtime/exit_codes.hpp"
#include "undertow/dds_runtime/heartbeat.hpp"
#include "undertow/dds_runtime/runtime.hpp"
#include "undertow/dds_runtime/topics.hpp"
#include "undertow/persistence/records.hpp"
#include "undertow/persistence/state_store.hpp"

namespace undertow::dds {
namespace {

using namespace std::chrono_literals;
namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;
using test::count;
using test::jsonLine;
using test::LaunchRun;
using test::profile;
using test::readFile;
using test::tail;

const std::string kBin = UNDERTOW_SERVICES_BIN_DIR;

/// Watches every service's heartbeat: when a process started after a given
/// instant is first heard (arrival - uptime > that instant).
class HeartbeatWatch {
 public:
  HeartbeatWatch(int domain, const std::string& participant_file) {
    RuntimeOptions o;
    o.service = "resume_test";
    o.domain_id = domain;
    o.qos_file = test::qosFile();
    o.participant_file = participant_file;
    o.participant_profile = "localhost_udp_only";
    rt_ = std::make_unique<Runtime>(o);
    rt_->makeReader<idl::Heartbeat>(topics::kHeartbeat, topics::kProfileHeartbeat, {}, [this](const idl::Heartbeat& h) {
      std::lock_guard<std::mutex> lock(mutex_);
      const auto now = Clock::now();
      seen_[h.service()].push_back({now, now - std::chrono::milliseconds(h.uptime_ms())});
    });
  }
  ~HeartbeatWatch() { rt_->shutdown(); }
  /// First time a `service` process started after `since` was heard.
  std::optional<Clock::time_point> restartedAfter(const std::string& service, Clock::time_point since) {
    std::lock_guard<std::mutex> lock(mutex_);
    for (const auto& b : seen_[service])
      if (b.started > since) return b.arrived;
    return std::nullopt;
  }

 private:
  struct Beat {
    Clock::time_point arrived, started;
  };
  std::unique_ptr<Runtime> rt_;
  std::mutex mutex_;
  std::map<std::string, std::vector<Beat>> seen_;
};

double median(std::vector<double> v) {
  if (v.empty()) return std::nan("");
  std::sort(v.begin(), v.end());
  return v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
}

std::string figures(const std::vector<double>& v) {
  std::ostringstream os;
  for (double x : v) os << (os.tellp() ? "," : "") << x;
  return os.str();
}

void expectSameResults(const std::string& reference, const std::string& resumed) {
  ASSERT_FALSE(reference.empty());
  ASSERT_FALSE(resumed.empty());
  for (const char* key : {"ok", "T_opt_s", "pattern_digest", "ilc_rms_mm", "trials", "signature_condition_number"}) {
    EXPECT_EQ(jsonLine(resumed, key), jsonLine(reference, key)) << key;
    EXPECT_FALSE(jsonLine(reference, key).empty()) << key;
  }
  EXPECT_EQ(jsonLine(reference, "ok"), "\"ok\": true,");
}

constexpr int kIterations = 10;  // 4 x 10 ILC trials + FF+FB + FB-only

/// report.json of an uninterrupted run (once per noise setting).
const std::string& referenceReport(bool noise = true) {
  static std::map<bool, std::string> reports;
  auto it = reports.find(noise);
  if (it == reports.end()) {
    LaunchRun run(noise ? "reference" : "reference_noise_free", noise ? 170 : 175, kIterations, noise);
    const int rc = run.wait(120s);
    EXPECT_EQ(rc, 0) << tail(run.log());
    EXPECT_EQ(count(run.log(), "msg=\"service restarted\""), 0u);
    it = reports.emplace(noise, run.report()).first;
  }
  return it->second;
}

/// Kills learning, synthesis, planner and supervisor in turn at random
/// points (seeded) and compares with the uninterrupted run.
void killEachInTurn(bool noise) {
  const std::string& reference = referenceReport(noise);
  ASSERT_FALSE(reference.empty());
  unsigned seed = static_cast<unsigned>(std::chrono::system_clock::now().time_since_epoch().count() % 1000000);
  if (const char* s = std::getenv("UNDERTOW_RESUME_SEED")) seed = static_cast<unsigned>(std::atoi(s));
  std::printf("%s: resume kill seed %u (UNDERTOW_RESUME_SEED=%u reproduces the kill points)\n", noise ? "noise on" : "noise off", seed, seed);
  std::mt19937 rng(seed);
  auto between = [&](int lo, int hi) { return std::uniform_int_distribution<int>(lo, hi)(rng); };

  const int domain = noise ? 171 : 176;
  LaunchRun run(noise ? "kills" : "kills_noise_free", domain, kIterations, noise);
  HeartbeatWatch watch(domain, run.work + "/participant_udp.xml");
  const std::string trial = "msg=\"ilc trial\"";
  auto learningOver = [](const std::string& l) { return l.find("msg=\"pattern published\" motion=r4") != std::string::npos; };
  std::vector<double> progress_s;
  std::vector<std::pair<std::string, Clock::time_point>> kills;
  std::size_t trials_seen = 0;
  for (const std::string service : {"learning", "synthesis", "planner", "supervisor"}) {
    // A random number of further ILC trials (or now, if learning is over).
    const std::size_t at = trials_seen + static_cast<std::size_t>(service == "learning" ? between(2, 8) : between(1, 3));
    ASSERT_TRUE(run.waitFor([&](const std::string& l) { return count(l, trial) >= at || learningOver(l); }, 60s))
        << tail(run.log());
    const std::string before = run.log();
    ASSERT_EQ(before.find("msg=\"campaign finished\""), std::string::npos) << "the campaign ended before " << service << " was killed";
    trials_seen = count(before, trial);
    const pid_t pid = run.pid(service);
    ASSERT_GT(pid, 0) << tail(before);
    const std::size_t restarts_before = count(before, "msg=\"service restarted\" service=" + service);
    const std::size_t states_before = count(before, "msg=\"campaign state\" state=learning");
    const auto killed = Clock::now();
    ASSERT_EQ(::kill(pid, SIGKILL), 0) << service;
    kills.emplace_back(service, killed);
    std::printf("killed %s (pid %d) after %zu ILC trials%s\n", service.c_str(), static_cast<int>(pid), trials_seen,
                learningOver(before) ? " (learning over)" : "");
    ASSERT_TRUE(run.waitFor([&](const std::string& l) {
      return count(l, "msg=\"service restarted\" service=" + service) > restarts_before;
    }, 20s)) << service << "\n" << tail(run.log());
    // Campaign progressing again: learning -> its next trial; supervisor -> it
    // reached the learning stage again (services alive, START re-sent).
    if (service == "learning") {
      ASSERT_TRUE(run.waitFor([&](const std::string& l) { return count(l, trial) > trials_seen; }, 30s)) << tail(run.log());
      progress_s.push_back(std::chrono::duration<double>(Clock::now() - killed).count());
      EXPECT_NE(run.log().find("msg=\"learning resumed\""), std::string::npos) << tail(run.log());
    } else if (service == "supervisor") {
      ASSERT_TRUE(run.waitFor([&](const std::string& l) { return count(l, "msg=\"campaign state\" state=learning") > states_before; }, 30s))
          << tail(run.log());
      progress_s.push_back(std::chrono::duration<double>(Clock::now() - killed).count());
      EXPECT_NE(run.log().find("msg=\"campaign resumed\""), std::string::npos) << tail(run.log());
    }
    trials_seen = count(run.log(), trial);
  }
  std::vector<double> back_s;
  for (const auto& [service, killed] : kills) {
    const auto deadline = Clock::now() + 20s;
    std::optional<Clock::time_point> back;
    while (!(back = watch.restartedAfter(service, killed)) && Clock::now() < deadline) std::this_thread::sleep_for(5ms);
    EXPECT_TRUE(back.has_value()) << service << " never heard again";
    if (back) back_s.push_back(std::chrono::duration<double>(*back - killed).count());
  }
  const int rc = run.wait(120s);
  const std::string log = run.log();
  ASSERT_EQ(rc, 0) << tail(log);
  EXPECT_NE(log.find("msg=\"campaign finished\" ok=true"), std::string::npos);
  // Each killed service was restarted (a service that crashes by itself is
  // restarted too and must not change the results either: noted, not failed).
  for (const char* s : {"learning", "synthesis", "planner", "supervisor"}) {
    const std::size_t n = count(log, std::string("msg=\"service restarted\" service=") + s);
    EXPECT_GE(n, 1u) << s;
    if (n > 1) std::printf("note: %s restarted %zu times (crashed by itself besides the kill)\n", s, n);
  }
  // One campaign: the restarted supervisor kept its id.
  std::smatch m;
  std::set<std::string> ids;
  const std::regex id_re("service=supervisor level=info msg=\"campaign state\" state=[a-z_]+ detail=\"?[^\"]*\"? campaign=([0-9]+)");
  for (auto it = std::sregex_iterator(log.begin(), log.end(), id_re); it != std::sregex_iterator(); ++it) ids.insert((*it)[1]);
  EXPECT_EQ(ids.size(), 1u) << "campaign ids: " << ids.size();
  SCOPED_TRACE(noise ? "sensor noise on: a trial running when learning was killed is executed again; identical only "
                      "if the gateway's noise depends on the trial alone (or the gateway answers a repeated request from its cache)"
                    : "sensor noise off");
  expectSameResults(reference, run.report());
  std::printf("resume figures: back (kill -> restarted process heard) learning,synthesis,planner,supervisor = %s s, "
              "median %.3f s; progress (kill -> learning's next trial / supervisor back in the campaign) = %s s, median %.3f s\n",
              figures(back_s).c_str(), median(back_s), figures(progress_s).c_str(), median(progress_s));
}

// As deployed: the gateway's configuration as deployed (sensor noise
// on). A trial that was running when learning was killed is executed again;
// its result is identical only if the backend's noise depends on the trial
// alone (not on how many trials ran before).
TEST(ResumeOverDds, EachTopsideServiceKilledAtARandomPointAndTheCampaignFinishesIdentically) { killEachInTurn(true); }

// The same with the backend's sensor noise off: the resume logic itself,
// whatever the backend's noise does.
TEST(ResumeOverDds, EachTopsideServiceKilledAtARandomPointNoiseFreeGatewayIdentical) { killEachInTurn(false); }

TEST(ResumeOverDds, PersistedSignatureAndExecutionAreReusedAfterAKill) {
  const std::string& reference = referenceReport();
  ASSERT_FALSE(reference.empty());
  LaunchRun run("late_kills", 172, kIterations);
  // Synthesis killed right after it published (and persisted) the signature:
  // the restarted one republishes the persisted signature, it does not recompute.
  ASSERT_TRUE(run.waitFor([](const std::string& l) { return l.find("msg=\"signature published\"") != std::string::npos; }, 60s))
      << tail(run.log());
  ASSERT_EQ(::kill(run.pid("synthesis"), SIGKILL), 0);
  // Supervisor killed right after the FF+FB execution: the restarted one gets
  // that execution's result from its state directory and runs only FB-only.
  ASSERT_TRUE(run.waitFor([](const std::string& l) { return l.find("msg=\"optimum executed\" id=ff_fb") != std::string::npos; }, 60s))
      << tail(run.log());
  ASSERT_EQ(::kill(run.pid("supervisor"), SIGKILL), 0);
  const int rc = run.wait(120s);
  const std::string log = run.log();
  ASSERT_EQ(rc, 0) << tail(log);
  EXPECT_NE(log.find("msg=\"signature restored\""), std::string::npos) << tail(log);
  EXPECT_NE(log.find("msg=\"campaign resumed\""), std::string::npos) << tail(log);
  EXPECT_NE(log.find("msg=\"optimum executed\" id=ff_fb rms_mm="), std::string::npos);
  EXPECT_NE(log.find("status=completed replayed=true"), std::string::npos) << tail(log);
  expectSameResults(reference, run.report());
  // The finished campaign leaves only its record (stage "done") in the
  // supervisor's state: a launcher restart of the supervisor (killed after
  // the report, before it exited) exits at once; a new launch starts a new
  // campaign.
  const std::string sup = run.work + "/state/supervisor";
  persistence::StateStore store(sup);
  ASSERT_EQ(store.list(), std::vector<std::string>{"campaign"});
  const persistence::CampaignRecord done = persistence::loadCampaignRecord(store, "campaign");
  EXPECT_EQ(done.stage, "done");
  auto startSupervisor = [&](const std::string& restarts, const std::string& log_name) {
    ::setenv("UNDERTOW_STATE_DIR", (run.work + "/state").c_str(), 1);
    ::setenv("UNDERTOW_CAMPAIGN_CONFIG", (run.work + "/campaign.yaml").c_str(), 1);
    ::setenv("UNDERTOW_RESTART_COUNT", restarts.c_str(), 1);
    auto p = std::make_unique<test::ChildProcess>(
        kBin + "/supervisor/undertow_supervisor",
        std::vector<std::string>{"--config", test::sourceDir() + "/config/services/supervisor.yaml", "--domain", "177"},
        run.work + "/" + log_name);
    for (const char* v : {"UNDERTOW_STATE_DIR", "UNDERTOW_CAMPAIGN_CONFIG", "UNDERTOW_RESTART_COUNT"}) ::unsetenv(v);
    return p;
  };
  auto restarted = startSupervisor("1", "supervisor_restarted.log");
  EXPECT_EQ(restarted->wait(20s), 0) << restarted->output();
  EXPECT_NE(restarted->output().find("msg=\"campaign already finished, nothing to resume\""), std::string::npos)
      << restarted->output();
  auto fresh = startSupervisor("0", "supervisor_fresh.log");
  const auto until = Clock::now() + 20s;
  while (fresh->output().find("state=wait_services") == std::string::npos && Clock::now() < until)
    std::this_thread::sleep_for(20ms);
  const std::string out = fresh->output();
  EXPECT_NE(out.find("state=wait_services"), std::string::npos) << out;
  EXPECT_EQ(out.find("campaign=" + std::to_string(done.campaign_id)), std::string::npos) << "not a new campaign: " << out;
  fresh->signal(SIGTERM);
  EXPECT_EQ(fresh->wait(20s), exit_code::kStopped) << fresh->output();  // its campaign stopped before it finished
}

TEST(ResumeOverDds, DamagedStateIsReportedNamingTheFileAndNotLoaded) {
  const std::string work = ::testing::TempDir() + "/resume_damaged";
  fs::remove_all(work);
  const std::string dir = work + "/state/learning";
  persistence::StateStore store(dir);
  persistence::save(store, "campaign", persistence::CampaignRecord{4242, 1, 1, "learning"});
  persistence::LearnerCheckpoint cp;
  cp.motion_id = "r1";
  persistence::save(store, "motion-r1-checkpoint", cp);
  std::filesystem::resize_file(store.pathOf("campaign"), std::filesystem::file_size(store.pathOf("campaign")) - 5);
  {  // one flipped payload bit
    std::fstream io(store.pathOf("motion-r1-checkpoint"), std::ios::in | std::ios::out | std::ios::binary);
    io.seekp(40);
    io.put('\x7f');
  }
  std::ofstream(dir + "/.m2-checkpoint.utstate.tmp.999.0") << "interrupted write";
  ::setenv("UNDERTOW_STATE_DIR", (work + "/state").c_str(), 1);
  test::ChildProcess learning(kBin + "/learning/undertow_learning",
                              {"--config", test::sourceDir() + "/config/services/learning.yaml", "--domain", "173"},
                              work + "/learning.log");
  ::unsetenv("UNDERTOW_STATE_DIR");
  RuntimeOptions o;
  o.service = "resume_test";
  o.domain_id = 173;
  o.qos_file = test::qosFile();
  Runtime rt(o);
  HealthMonitor health(rt, 1000ms);
  ASSERT_TRUE(health.waitAlive({"learning"}, 30s)) << learning.output();
  std::this_thread::sleep_for(300ms);
  EXPECT_TRUE(health.alive("learning"));  // it did not crash on damaged state
  const std::string out = learning.output();
  EXPECT_NE(out.find("msg=\"damaged state file not loaded\" key=campaign status=truncated"), std::string::npos) << out;
  EXPECT_NE(out.find(store.pathOf("campaign")), std::string::npos) << out;
  EXPECT_NE(out.find("key=motion-r1-checkpoint status=\"payload checksum mismatch\""), std::string::npos) << out;
  EXPECT_NE(out.find(store.pathOf("motion-r1-checkpoint")), std::string::npos) << out;
  EXPECT_NE(out.find("temp_files_removed=1"), std::string::npos) << out;
  EXPECT_NE(out.find("msg=\"campaign state not resumed\""), std::string::npos) << out;
  EXPECT_EQ(out.find("msg=\"campaign state restored\""), std::string::npos) << out;  // nothing loaded
  EXPECT_FALSE(fs::exists(dir + "/.m2-checkpoint.utstate.tmp.999.0"));
  learning.signal(SIGTERM);
  EXPECT_EQ(learning.wait(10s), 0) << learning.output();
  fs::remove_all(work);
}

TEST(ResumeOverDds, LauncherAloneWithTheGatewayRestartsItOnCrashAndStopsOnSigterm) {
  const std::string work = ::testing::TempDir() + "/resume_gateway_only";
  fs::remove_all(work);
  fs::create_directories(work);
  const std::string p = profile(work);
  test::ChildProcess launcher(kBin + "/launcher/undertow_launch", {"--profile", p, "--only", "gateway", "--domain", "174"},
                              work + "/launch.log");
  auto pidOf = [&]() {
    const std::string text = launcher.output();
    const std::regex re("msg=\"service (started|restarted)\" service=gateway pid=([0-9]+)");
    pid_t pid = -1;
    for (auto it = std::sregex_iterator(text.begin(), text.end(), re); it != std::sregex_iterator(); ++it)
      pid = static_cast<pid_t>(std::stol((*it)[2]));
    return pid;
  };
  auto waitLine = [&](const std::string& what, std::size_t n) {
    const auto end = Clock::now() + 20s;
    while (Clock::now() < end) {
      if (count(launcher.output(), what) >= n) return true;
      std::this_thread::sleep_for(10ms);
    }
    return false;
  };
  ASSERT_TRUE(waitLine("service=gateway level=info msg=starting", 1)) << launcher.output();
  const pid_t first = pidOf();
  ASSERT_GT(first, 0);
  ASSERT_EQ(::kill(first, SIGKILL), 0);
  ASSERT_TRUE(waitLine("msg=\"service restarted\" service=gateway", 1)) << launcher.output();
  ASSERT_TRUE(waitLine("service=gateway level=info msg=starting", 2)) << launcher.output();
  EXPECT_NE(pidOf(), first);
  std::this_thread::sleep_for(300ms);
  EXPECT_EQ(launcher.wait(300ms), -1) << "the launcher must keep running without a wait_for service";
  launcher.signal(SIGTERM);
  EXPECT_EQ(launcher.wait(20s), 0) << launcher.output();
  EXPECT_EQ(count(launcher.output(), "msg=\"service restarted\""), 1u) << "restarted while stopping";
  fs::remove_all(work);
}

TEST(ResumeOverDds, LauncherRefusesABadRestartPolicyNamingTheKey) {
  const std::string work = ::testing::TempDir() + "/resume_bad_policy";
  fs::create_directories(work);
  const std::string p = profile(work, "{policy: always}");
  test::ChildProcess launcher(kBin + "/launcher/undertow_launch", {"--profile", p}, work + "/launch.log");
  EXPECT_EQ(launcher.wait(20s), 2);
  const std::string out = launcher.output();
  EXPECT_NE(out.find(p), std::string::npos) << out;
  EXPECT_NE(out.find("restart.policy"), std::string::npos) << out;
  fs::remove_all(work);
}

}  // namespace
}  // namespace undertow::dds
