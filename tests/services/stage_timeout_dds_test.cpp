// Stage timeouts over DDS: the five services but a planner that beats and
// never answers (this test process). The plan stage ends the campaign at
// supervisor_service.stage_timeouts.plan_s: the launcher exits non-zero, the
// campaign report says failed with CAMPAIGN_FAILURE_STAGE_TIMEOUT in
// STAGE_PLAN, the gateway got the CAMPAIGN_STOP (its safe hold; trials
// refused) and the RELEASE of its claim. Domain 102.

#include <gtest/gtest.h>

#include <chrono>
#include <fstream>
#include <regex>
#include <string>

#include "launch_run.hpp"

namespace undertow::dds {
namespace {

using namespace std::chrono_literals;

TEST(StageTimeout, APlannerThatNeverAnswersEndsTheCampaignAtPlanSWithTheTypedReason) {
  const int domain = 102;
  const std::string work = ::testing::TempDir() + "/stage_timeout_dds";
  std::filesystem::remove_all(work);
  std::filesystem::create_directories(work);
  const std::string cfg = test::sourceDir() + "/config/services/";
  std::string sup = test::readFile(cfg + "supervisor.yaml");
  sup = std::regex_replace(sup, std::regex("\\.\\./"), test::sourceDir() + "/config/");
  sup = std::regex_replace(sup, std::regex("supervisor_service:\\n"), "supervisor_service:\n  stage_timeouts: {plan_s: 2}\n");
  std::ofstream(work + "/supervisor.yaml") << sup;
  std::ofstream(work + "/profile.yaml") << "deployment: test\ndomain_id: 0\nwait_for: supervisor\nstop_timeout_s: 5\n"
                                        << "services:\n"
                                        << "  - {name: gateway, config: " << cfg << "gateway.yaml}\n"
                                        << "  - {name: synthesis, config: " << cfg << "synthesis.yaml}\n"
                                        << "  - {name: learning, config: " << cfg << "learning.yaml}\n"
                                        << "  - {name: supervisor, config: " << work << "/supervisor.yaml}\n";
  // The planner: alive (heartbeats), never plans.
  Runtime planner(test::clientOptions(domain, "planner"));
  HeartbeatPublisher beats(planner, "planner", 200ms);
  beats.setState(idl::HEALTH_OK, idl::ACTIVITY_WAITING, "waiting for a signature (never answers)");
  auto& reports = planner.makeReader<idl::CampaignReport>(topics::kCampaignReport, topics::kProfileLatched);
  test::ChildProcess launcher(test::launch_detail::kServicesBin + "/launcher/undertow_launch",
                              {"--profile", work + "/profile.yaml", "--domain", std::to_string(domain), "--campaign",
                               test::reducedCampaign(work, 2), "--out", work + "/out", "--participant-file",
                               test::udpOnlyParticipant(work), "--participant-profile", "localhost_udp_only"},
                              work + "/launch.log");
  const int rc = launcher.wait(180s);
  const std::string log = launcher.output();
  EXPECT_NE(rc, 0) << test::tail(log);
  EXPECT_GE(rc, 0) << test::tail(log);
  EXPECT_NE(log.find("msg=\"campaign failed\" state=plan failure=stage_timeout"), std::string::npos) << test::tail(log);
  EXPECT_NE(log.find("stage_timeouts.plan_s (2 s) exceeded"), std::string::npos) << test::tail(log);
  EXPECT_NE(log.find("service=gateway level=warn msg=\"campaign stop\""), std::string::npos) << test::tail(log);
  EXPECT_NE(log.find("service=gateway level=info msg=\"claim released\""), std::string::npos) << test::tail(log);
  std::optional<idl::CampaignReport> failed;
  while (auto r = reports.take(2s)) {
    if (r->finished()) failed = *r;
  }
  ASSERT_TRUE(failed) << test::tail(log);
  EXPECT_EQ(failed->stage(), idl::STAGE_FAILED);
  EXPECT_EQ(failed->failure(), idl::CAMPAIGN_FAILURE_STAGE_TIMEOUT);
  EXPECT_EQ(failed->failed_stage(), idl::STAGE_PLAN);
  EXPECT_EQ(failed->arm(), "arm");
}

}  // namespace
}  // namespace undertow::dds
