// The supervisor's decisions on typed service status (supervisor.hpp),
// without DDS: heartbeats as the HealthMonitor would hand them over.

#include <gtest/gtest.h>

#include "undertow/campaign/supervisor.hpp"

namespace undertow::campaign {
namespace {

constexpr std::uint32_t kVersion = 2;

ServiceStatus beat(const std::string& service, ServiceActivity activity = ServiceActivity::Waiting,
                   HealthState state = HealthState::Ok, ServiceError error = ServiceError::None) {
  ServiceStatus s;
  s.service = service;
  s.interface_version = kVersion;
  s.state = state;
  s.activity = activity;
  s.error = error;
  s.alive = true;
  return s;
}

const std::vector<std::string> kWatched = {"gateway", "learning", "synthesis", "planner"};

TEST(SupervisorDecisions, HealthyServicesOfTheSameVersionAreNoProblem) {
  EXPECT_EQ(peerProblem({beat("gateway"), beat("learning"), beat("synthesis"), beat("planner")}, kWatched, kVersion),
            std::nullopt);
}

TEST(SupervisorDecisions, AWatchedServiceOfAnotherInterfaceVersionIsANamedError) {
  ServiceStatus old = beat("planner");
  old.interface_version = 1;
  const auto why = peerProblem({beat("gateway"), old}, kWatched, kVersion);
  ASSERT_TRUE(why);
  EXPECT_EQ(*why, "interface version mismatch: planner speaks interface 1, this supervisor 2");
  // Not watched, or silent: not this campaign's business.
  EXPECT_EQ(peerProblem({old}, {"gateway"}, kVersion), std::nullopt);
  old.alive = false;
  EXPECT_EQ(peerProblem({old}, kWatched, kVersion), std::nullopt);
}

TEST(SupervisorDecisions, OnlyErrorsThatEndACampaignEndIt) {
  ServiceStatus synthesis = beat("synthesis", ServiceActivity::Waiting, HealthState::Degraded, ServiceError::Signature);
  synthesis.detail = "signature: condition number 1e9 above max_condition";
  const auto why = peerProblem({beat("gateway"), synthesis}, kWatched, kVersion);
  ASSERT_TRUE(why);
  EXPECT_EQ(*why, "synthesis reports error signature: signature: condition number 1e9 above max_condition");
  // A latched e-stop or a non-optimal plan show where they matter (refused trials, the Plan), not here.
  EXPECT_EQ(peerProblem({beat("gateway", ServiceActivity::Idle, HealthState::Degraded, ServiceError::Estop),
                         beat("planner", ServiceActivity::Waiting, HealthState::Degraded, ServiceError::Plan)},
                        kWatched, kVersion),
            std::nullopt);
  // The detail's text is never read: an error word in it alone decides nothing.
  ServiceStatus chatty = beat("learning", ServiceActivity::Working);
  chatty.detail = "error: just a word";
  EXPECT_EQ(peerProblem({chatty}, kWatched, kVersion), std::nullopt);
  EXPECT_TRUE(endsCampaign(ServiceError::Signature));
  EXPECT_FALSE(endsCampaign(ServiceError::None));
}

TEST(SupervisorDecisions, AnIdleLearnerGetsTheStartAgainABusyOneDoesNot) {
  EXPECT_TRUE(learnerIdle({beat("gateway"), beat("learning", ServiceActivity::Idle)}));
  EXPECT_FALSE(learnerIdle({beat("learning", ServiceActivity::Working)}));
  ServiceStatus silent = beat("learning", ServiceActivity::Idle);
  silent.alive = false;
  EXPECT_FALSE(learnerIdle({silent}));
  ServiceStatus named_idle = beat("learning", ServiceActivity::Working);
  named_idle.detail = "idle";  // text is not the activity
  EXPECT_FALSE(learnerIdle({named_idle}));
}

TEST(SupervisorDecisions, StageNamesAreTheMetricsAndJournalNames) {
  EXPECT_STREQ(toString(CampaignStage::WaitServices), "wait_services");
  EXPECT_STREQ(toString(CampaignStage::Refine), "refine");
  EXPECT_STREQ(toString(CampaignStage::Failed), "failed");
}

}  // namespace
}  // namespace undertow::campaign
