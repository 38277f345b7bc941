// Refinement rounds on the analytic reference arm (gateway.backend: analytic:
// the paper's arm in water by its own forward dynamics, no noise, no delay),
// whole campaigns in process, checked against the arm's exact inverse
// dynamics: config/campaign/analytic_refined.yaml comes within 0.1 % of the
// true optimum (0.089 % with paper.yaml's bend pass) within 1.02 x the
// current limits, where the paper's method alone (analytic.yaml) stays 0.3 %
// slow.
#include <gtest/gtest.h>

#include <string>

#include "undertow/campaign/analytic_truth.hpp"
#include "undertow/campaign/campaign.hpp"
#include "undertow/campaign/in_process_executor.hpp"
#include "undertow/campaign/report.hpp"
#include "../support/test_support.hpp"

namespace {

using namespace undertow;

struct Outcome {
  campaign::CampaignReport report;
  campaign::CampaignSettings settings;
};

Outcome run(const std::string& name) {
  Outcome o{{}, campaign::CampaignSettings::loadFile(undertow::test::sourceDir() + "/config/campaign/" + name)};
  auto executor = campaign::InProcessTrialExecutor::fromCampaign(o.settings);
  const auto* analytic = dynamic_cast<const gateway::AnalyticBackend*>(&executor->backend());
  if (analytic == nullptr) throw std::logic_error(name + " does not run on the analytic backend");
  o.report = campaign::runCampaign(*executor, o.settings, {}, campaign::analyticTruthModel(analytic->options()));
  return o;
}

double ratio(const Outcome& o) { return o.report.plan.duration_s / o.report.truth_plan->duration_s; }

TEST(AnalyticRefinement, ReachesTheTrueOptimumWithinTheLimits) {
  const Outcome paper = run("analytic.yaml");
  ASSERT_TRUE(paper.report.failure.empty()) << paper.report.failure;
  ASSERT_TRUE(paper.report.truth_plan.has_value());
  EXPECT_GT(ratio(paper), 1.0025);  // measured 1.0032: the paper's method alone

  const Outcome refined = run("analytic_refined.yaml");
  const campaign::CampaignReport& r = refined.report;
  ASSERT_TRUE(r.failure.empty()) << r.failure;
  ASSERT_TRUE(r.truth_plan.has_value());
  EXPECT_TRUE(r.refinement_converged);
  ASSERT_FALSE(r.refinement.empty());
  for (const campaign::RefinementRound& round : r.refinement) EXPECT_TRUE(round.accepted) << round.reason;
  EXPECT_LE(ratio(refined), 1.001);  // measured 1.00089 (bend_passes: 1)
  EXPECT_LT(ratio(refined), ratio(paper) - 0.001);
  EXPECT_GE(ratio(refined), 0.999);
  EXPECT_LE(r.trials, 62 + 45);
  // The arm's exact current along the executed plan, and what the drive applied.
  const campaign::CurrentFigures truth = campaign::currentFigures(
      r.u_true_motion, refined.settings.planner_limits.u_min, refined.settings.planner_limits.u_max,
      refined.settings.trial.period_s, 0.0);
  for (Eigen::Index j = 0; j < truth.peak_ratio.size(); ++j) EXPECT_LE(truth.peak_ratio(j), 1.02) << "joint " << j + 1;
  const campaign::CurrentFigures first = campaign::currentFigures(
      r.u_true_first_motion, refined.settings.planner_limits.u_min, refined.settings.planner_limits.u_max,
      refined.settings.trial.period_s, 0.0);
  // Faster than the first plan by 0.23 % for 0.2 % more of the limit at its
  // peak (measured 1.014 against 1.012): the rounds trade, within 1.02.
  EXPECT_LT(r.plan.duration_s, r.first_plan.duration_s * (1.0 - 0.002));
  EXPECT_LT(truth.peak_ratio.maxCoeff(), first.peak_ratio.maxCoeff() + 0.005);
  for (const campaign::ExecutionOutcome& e : r.executions) {
    if (e.id == "ff_fb") {
      EXPECT_EQ(e.result.saturation_count.sum(), 0);
    }
  }
}

}  // namespace
