// Refinement rounds over DDS: the five services under the launcher (fast
// mode, state directory, restart on crash) run a reduced campaign with
// refinement, and report.json must be IDENTICAL to the in-process
// `undertow_pipeline experiment` of the same configuration (T_opt, every
// learning curve including the copies', every pattern digest, the rounds).
// Then the same with the learning service, and with the supervisor, killed
// (SIGKILL) in the middle of a refinement round: the campaign resumes and the
// results stay identical. The gateway's sensor noise is on (it depends on
// the trial's content alone, so a trial run again is identical).
// Domains 210..214.

#include <gtest/gtest.h>

#include <signal.h>

#include <string>

#include "child_process.hpp"
#include "dds_test_support.hpp"
#include "launch_run.hpp"

namespace undertow::dds {
namespace {

using namespace std::chrono_literals;
using test::count;
using test::jsonLine;
using test::LaunchRun;
using test::readFile;
using test::tail;

constexpr int kIterations = 6;  // 4 x 6 ILC trials
// One round of two copies (4 trials each), then a second round of one copy;
// then FF+FB and FB-only. Copies of 4 trials improve on their first by less
// than refinement.max_rms_ratio's 0.8 (0.71 -> 0.59 mm): the ratio is opened
// here, what is under test is the rounds' way over DDS.
const std::string kRefinement =
    "\n  refinement:\n    slowdowns: [[1.15, 1.4], [1.1]]\n    iterations: 4\n    average_last: 2\n"
    "    max_rms_ratio: 1.5\n";

/// report.json of the in-process experiment on `campaign` (run once).
const std::string& inProcessReport(const std::string& campaign) {
  static std::string report;
  if (report.empty()) {
    const std::string out = ::testing::TempDir() + "/refinement_in_process";
    test::ChildProcess p(UNDERTOW_PIPELINE_EXE, {"experiment", "--config", campaign, "--out", out, "--quiet"},
                         out + ".log");
    EXPECT_EQ(p.wait(60s), 0) << p.output();
    report = readFile(out + "/report.json");
  }
  return report;
}

void expectIdentical(const std::string& in_process, const std::string& dds) {
  ASSERT_FALSE(in_process.empty());
  ASSERT_FALSE(dds.empty());
  for (const char* key : {"ok", "T_opt_s", "T_star_s", "pattern_digest", "ilc_rms_mm", "trials",
                          "signature_condition_number", "refinement", "tracking_rms_mm", "plan_true_peak_current_ratio",
                          "first_plan_true_peak_current_ratio", "star_plan_true_peak_current_ratio"}) {
    EXPECT_EQ(jsonLine(dds, key), jsonLine(in_process, key)) << key;
    EXPECT_FALSE(jsonLine(in_process, key).empty()) << key;
  }
  EXPECT_EQ(jsonLine(in_process, "ok"), "\"ok\": true,");
  // The configuration runs at least one accepted round.
  const std::string rounds = jsonLine(in_process, "refinement");
  EXPECT_NE(rounds.find("\"accepted\": true"), std::string::npos) << rounds;
}

TEST(RefinementOverDds, FiveServicesGiveTheInProcessResultsBitForBit) {
  LaunchRun run("refinement", 210, kIterations, true, kRefinement);
  const int rc = run.wait(90s);
  const std::string log = run.log();
  ASSERT_EQ(rc, 0) << tail(log);
  EXPECT_EQ(count(log, "msg=\"service restarted\""), 0u);
  EXPECT_NE(log.find("msg=\"refinement round 1: T_opt"), std::string::npos) << tail(log);
  EXPECT_NE(log.find("msg=\"pattern published\" motion=q1_2"), std::string::npos) << tail(log);
  expectIdentical(inProcessReport(run.work + "/campaign.yaml"), run.report());
}

/// Kills `service` after `trials` ILC trials of copy q1_1 (or q1_2), then
/// expects the campaign to finish with the in-process results.
void killMidRefinement(const std::string& name, int domain, const std::string& service, const std::string& copy,
                       std::size_t trials) {
  LaunchRun run(name, domain, kIterations, true, kRefinement);
  const std::string trial = "msg=\"ilc trial\" motion=" + copy + " ";
  ASSERT_TRUE(run.waitFor([&](const std::string& l) { return count(l, trial) >= trials; }, 60s)) << tail(run.log());
  ASSERT_EQ(run.log().find("msg=\"campaign finished\""), std::string::npos);
  const pid_t pid = run.pid(service);
  ASSERT_GT(pid, 0);
  ASSERT_EQ(::kill(pid, SIGKILL), 0) << service;
  const int rc = run.wait(90s);
  const std::string log = run.log();
  ASSERT_EQ(rc, 0) << tail(log);
  EXPECT_GE(count(log, "msg=\"service restarted\" service=" + service), 1u) << tail(log);
  if (service == "supervisor") {
    EXPECT_NE(log.find("msg=\"campaign resumed\""), std::string::npos) << tail(log);
  } else {
    EXPECT_NE(log.find("msg=\"refinement started\""), std::string::npos) << tail(log);
  }
  expectIdentical(inProcessReport(run.work + "/campaign.yaml"), run.report());
}

TEST(RefinementOverDds, LearningKilledMidRefinementResumesIdentically) {
  killMidRefinement("refinement_kill_learning", 211, "learning", "q1_1", 2);
}

TEST(RefinementOverDds, SupervisorKilledMidRefinementReplaysTheRoundsIdentically) {
  killMidRefinement("refinement_kill_supervisor", 212, "supervisor", "q1_2", 1);
}

}  // namespace
}  // namespace undertow::dds
