// One campaign per arm: a second supervisor started on the domain of a
// running campaign is refused (exit 4) within 2 s with a message naming the
// running campaign, sends nothing, and the running campaign's report is
// identical to a lone run's. Domains 226..227.

#include <gtest/gtest.h>

#include <chrono>
#include <cstdio>
#include <regex>
#include <string>

#include "child_process.hpp"
#include "launch_run.hpp"
#include "undertow/dds_runtime/exit_codes.hpp"

namespace undertow::dds {
namespace {

using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

TEST(Ownership, ASecondSupervisorForTheSameArmIsRefusedNamingTheRunningCampaign) {
  // 15 ILC trials per motion (62 trials, several seconds in fast mode): with
  // 2 (10 trials, ~1 s) the first campaign could end, and its services stop,
  // before the second supervisor had discovered them on a loaded machine.
  test::LaunchRun lone("ownership_lone", 226, 15);
  ASSERT_EQ(lone.wait(180s), 0) << test::tail(lone.log());

  test::LaunchRun run("ownership_first", 227, 15);
  ASSERT_TRUE(run.waitFor([](const std::string& l) { return l.find("msg=\"trial started\"") != std::string::npos; }, 60s))
      << test::tail(run.log());
  std::smatch m;
  const std::string log = run.log();
  ASSERT_TRUE(std::regex_search(log, m, std::regex("state=learning detail=[^ ]* campaign=([0-9]+)"))) << test::tail(log);
  const std::string first_id = m[1];
  // The second launcher: the same profile, only its supervisor, its own output.
  const auto t0 = Clock::now();
  test::ChildProcess second(test::launch_detail::kServicesBin + "/launcher/undertow_launch",
                            {"--profile", run.work + "/profile.yaml", "--only", "supervisor", "--domain", "227",
                             "--campaign", run.work + "/campaign.yaml", "--out", run.work + "/out_second",
                             "--participant-file", run.work + "/participant_udp.xml", "--participant-profile", "localhost_udp_only"},
                            run.work + "/second.log");
  const int rc = second.wait(20s);
  const double refused_s = std::chrono::duration<double>(Clock::now() - t0).count();
  std::printf("[ figure ] second supervisor refused after %.2f s (process start to exit)\n", refused_s);
  EXPECT_EQ(rc, exit_code::kRefused) << second.output();
  EXPECT_LE(refused_s, 2.0);
  EXPECT_NE(second.output().find("campaign refused: the arm is owned by another campaign"), std::string::npos) << second.output();
  EXPECT_NE(second.output().find("owner=" + first_id), std::string::npos) << second.output();
  EXPECT_EQ(second.output().find("msg=\"campaign state\" state=learning"), std::string::npos) << second.output();

  ASSERT_EQ(run.wait(180s), 0) << test::tail(run.log());
  const std::string a = lone.report(), b = run.report();
  for (const char* key : {"T_opt_s", "pattern_digest", "tracking_rms_mm", "signature_condition_number", "peak_current_ratio"}) {
    EXPECT_FALSE(test::jsonLine(a, key).empty()) << key;
    EXPECT_EQ(test::jsonLine(a, key), test::jsonLine(b, key)) << key;
  }
}

}  // namespace
}  // namespace undertow::dds
