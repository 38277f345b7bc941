// The paper's whole campaign in process with the gateway on the BPL backend
// (config/gateway/gateway_bpl.yaml) against the BPL arm emulator on loopback
// (lock-step timing), compared with the same campaign on the direct MuJoCo
// backend (config/gateway/gateway.yaml): it completes, and T_opt agrees
// within 2%.
#include <gtest/gtest.h>

#include <chrono>
#include <cstdio>

#include "../support/bpl_emulator.hpp"
#include "undertow/campaign/in_process_executor.hpp"
#include "undertow/bpl/bpl_backend.hpp"
#include "undertow/campaign/campaign.hpp"

namespace {

using namespace undertow;
using namespace undertow::test;

// Trials that completed: every learning iteration recorded plus the executions.
int completedTrials(const campaign::CampaignReport& r) {
  int n = 0;
  for (const auto& l : r.learning) n += static_cast<int>(l.rms_mm.size());
  for (const auto& e : r.executions) n += e.result.status == gateway::TrialStatus::Completed ? 1 : 0;
  return n;
}

TEST(BplCampaign, CompletesThroughTheProtocolWithTheDirectBackendsOptimum) {
  bpl::registerBplBackend();
  campaign::CampaignSettings settings =
      campaign::CampaignSettings::loadFile(sourceDir() + "/config/campaign/paper.yaml");

  const auto t0 = std::chrono::steady_clock::now();
  auto direct_executor = campaign::InProcessTrialExecutor::fromConfigFile(sourceDir() + "/config/gateway/gateway.yaml");
  const campaign::CampaignReport direct = campaign::runCampaign(*direct_executor, settings);
  const auto t1 = std::chrono::steady_clock::now();
  ASSERT_TRUE(direct.ok) << direct.failure;

  // The emulator listens on gateway_bpl.yaml's port (6789, lock-step timing).
  EmulatorProcess emulator(EmulatorTiming::Lockstep, {"--port", "6789"});
  ASSERT_EQ(emulator.udpPort(), 6789);
  auto bpl_executor = campaign::InProcessTrialExecutor::fromConfigFile(sourceDir() + "/config/gateway/gateway_bpl.yaml");
  ASSERT_EQ(bpl_executor->backend().kind(), "bpl");
  const campaign::CampaignReport over_bpl = campaign::runCampaign(*bpl_executor, settings);
  const auto t2 = std::chrono::steady_clock::now();
  ASSERT_TRUE(over_bpl.ok) << over_bpl.failure;

  // A transient demand-watchdog hold (a stalled control loop on a loaded
  // machine) costs one trial, which is repeated: the completed trials are the
  // same, the repeats are counted.
  EXPECT_EQ(completedTrials(over_bpl), completedTrials(direct));
  EXPECT_EQ(direct.trials, completedTrials(direct));
  EXPECT_LE(over_bpl.trials - completedTrials(over_bpl), 3) << "more than three trials repeated";
  ASSERT_EQ(over_bpl.plan.status, PlanStatus::Optimal) << over_bpl.plan.message;
  const double ratio = over_bpl.plan.duration_s / direct.plan.duration_s;
  EXPECT_LT(std::abs(ratio - 1.0), 0.02) << "T_opt over BPL " << over_bpl.plan.duration_s << " s, direct "
                                         << direct.plan.duration_s << " s";
  ASSERT_EQ(over_bpl.executions.size(), 2u);
  for (const auto& e : over_bpl.executions) {
    EXPECT_EQ(e.result.status, gateway::TrialStatus::Completed) << e.id << ": " << e.result.reason;
  }
  // Learning converged through the protocol as it does directly.
  ASSERT_EQ(over_bpl.learning.size(), direct.learning.size());
  for (std::size_t i = 0; i < direct.learning.size(); ++i) {
    EXPECT_LT(over_bpl.learning[i].rms_mm.back(), 2.0 * direct.learning[i].rms_mm.back() + 0.05)
        << over_bpl.learning[i].motion_id;
  }
  std::printf("T_opt direct %.6f s, over BPL %.6f s (ratio %.6f), %d trial(s) repeated; wall: direct %.1f s, BPL lock-step %.1f s\n",
              direct.plan.duration_s, over_bpl.plan.duration_s, ratio, over_bpl.trials - completedTrials(over_bpl),
              std::chrono::duration<double>(t1 - t0).count(), std::chrono::duration<double>(t2 - t1).count());
}

TEST(BplCampaign, IsDeterministicInLockstep) {
  bpl::registerBplBackend();
  campaign::CampaignSettings settings =
      campaign::CampaignSettings::loadFile(sourceDir() + "/config/campaign/paper.yaml");
  settings.learning.iterations = 2;
  settings.learning.average_last = 1;
  auto run = [&] {
    EmulatorProcess emulator(EmulatorTiming::Lockstep, {"--port", "6789"});
    auto executor = campaign::InProcessTrialExecutor::fromConfigFile(sourceDir() + "/config/gateway/gateway_bpl.yaml");
    return campaign::runCampaign(*executor, settings);
  };
  const campaign::CampaignReport a = run();
  const campaign::CampaignReport b = run();
  ASSERT_TRUE(a.ok) << a.failure;
  ASSERT_TRUE(b.ok) << b.failure;
  ASSERT_EQ(a.learning.size(), b.learning.size());
  for (std::size_t i = 0; i < a.learning.size(); ++i) {
    EXPECT_EQ(a.learning[i].rms_mm, b.learning[i].rms_mm) << a.learning[i].motion_id;
  }
  EXPECT_EQ(a.plan.duration_s, b.plan.duration_s);
  EXPECT_TRUE(a.executions[0].result.q == b.executions[0].result.q);
}

}  // namespace
