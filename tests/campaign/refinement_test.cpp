// Refinement rounds (refinement.hpp) and the report's current figures,
// hermetic: signatures and patterns are synthesised, no plant.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "undertow/campaign/refinement.hpp"
#include "undertow/campaign/report.hpp"
#include "undertow/config/node.hpp"
#include "undertow/math/resampling.hpp"
#include "undertow/math/signature.hpp"

namespace {

using namespace undertow;

BaseGrid grid() {
  BaseGrid g;
  g.dt = 0.01;
  g.samples = 181;
  return g;
}

DynamicsSignature smoothSignature(double scale, double phase) {
  const BaseGrid g = grid();
  DynamicsSignature s;
  s.grid = g;
  for (Eigen::MatrixXd* m : {&s.f1, &s.f2, &s.f3, &s.f4}) m->resize(2, g.samples);
  for (int k = 0; k < g.samples; ++k) {
    const double t = g.time(k);
    for (int j = 0; j < 2; ++j) {
      s.f1(j, k) = 0.5 + 0.1 * j + scale * 0.0 * t;
      s.f2(j, k) = scale * 0.02 * std::sin(2.0 * t + phase + j);
      s.f3(j, k) = scale * 0.01 * std::cos(3.0 * t + phase - j);
      s.f4(j, k) = scale * 0.004 * std::sin(1.5 * t + phase);
    }
  }
  return s;
}

Plan fastPlan() {
  Plan p;
  p.grid = grid();
  p.status = PlanStatus::Optimal;
  p.lambda.resize(p.grid.samples);
  for (int k = 0; k < p.grid.samples; ++k) p.lambda[k] = 0.15 + 0.2 * std::sin(M_PI * p.grid.time(k) / 1.8);
  p.dlambda = Eigen::VectorXd::Zero(p.grid.samples);
  p.duration_s = 0.0;
  return p;
}

Eigen::MatrixXd alongScale(const DynamicsSignature& s, const TimeScale& scale) {
  Eigen::VectorXd l(s.grid.samples), dl(s.grid.samples);
  for (int k = 0; k < s.grid.samples; ++k) {
    l[k] = scale.lambda(s.grid.time(k));
    dl[k] = scale.dlambda(s.grid.time(k));
  }
  return synthesizeOnBaseGrid(s, l, dl);
}

// Copies learned exactly on a "plant" whose signature is `truth`: after one
// round the corrected signature predicts the plan's own current exactly,
// although f2, f3 AND f4 of the previous signature were wrong (f1 right).
TEST(Refinement, CorrectionReproducesThePlantAlongThePlan) {
  DynamicsSignature truth = smoothSignature(1.0, 0.0);
  DynamicsSignature previous = truth;
  const DynamicsSignature error = smoothSignature(0.5, 1.3);
  previous.f2 += error.f2;
  previous.f3 += error.f3;
  previous.f4 += error.f4;
  const Plan plan = fastPlan();
  const std::vector<double> cs = {1.6, 1.2};
  std::vector<LearnedPattern> copies;
  const double period = 2e-5;  // fine, so that resampling adds ~nothing
  for (std::size_t i = 0; i < cs.size(); ++i) {
    const campaign::BasicMotion m = campaign::slowedCopy(plan, cs[i], campaign::refinementMotionId(1, static_cast<int>(i)));
    EXPECT_EQ(m.id, "q1_" + std::to_string(i + 1));
    EXPECT_NEAR(m.scale.lambda(0.9), cs[i] * plan.lambda[90], 1e-12);
    copies.push_back({m.scale, period, synthesize(truth, m.scale, period)});
  }
  const TimeScale at_plan = campaign::slowedCopy(plan, 1.0, "plan").scale;
  const double before = (alongScale(previous, at_plan) - alongScale(truth, at_plan)).cwiseAbs().maxCoeff();
  const DynamicsSignature corrected = campaign::refinedSignature(previous, copies, cs);
  const double after = (alongScale(corrected, at_plan) - alongScale(truth, at_plan)).cwiseAbs().maxCoeff();
  EXPECT_GT(before, 0.05);  // the error is large at the plan's speed (a up to ~7)
  EXPECT_LT(after, 1e-6);   // and gone after the correction
  EXPECT_TRUE(corrected.f1.isApprox(previous.f1));
  EXPECT_TRUE(corrected.f4.isApprox(previous.f4));
  // One copy: delta_f3 alone, still exact on that copy's own ray.
  const DynamicsSignature one = campaign::refinedSignature(previous, {copies[1]}, {cs[1]});
  EXPECT_LT((alongScale(one, copies[1].scale) - alongScale(truth, copies[1].scale)).cwiseAbs().maxCoeff(), 1e-6);
  EXPECT_THROW(campaign::refinedSignature(previous, copies, {1.2, 1.2}), std::invalid_argument);
  EXPECT_THROW(campaign::refinedSignature(previous, {}, {}), std::invalid_argument);
}

TEST(Refinement, ACopyBeyondTheDriveLimitIsRefusedWithJointAndTime) {
  const DynamicsSignature s = smoothSignature(1.0, 0.0);
  campaign::TrialSettings trial;
  trial.period_s = 0.001;
  trial.u_max = Eigen::Vector2d(0.55, 2.0);
  trial.u_min = -trial.u_max;
  const campaign::BasicMotion copy = campaign::slowedCopy(fastPlan(), 1.0, "q1_1");
  try {
    campaign::copyInitialFeedforward(s, copy.scale, trial);
    ADD_FAILURE() << "expected a refusal";
  } catch (const std::invalid_argument& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("joint 1"), std::string::npos) << what;
    EXPECT_NE(what.find("drive limits"), std::string::npos) << what;
  }
  trial.u_max = Eigen::Vector2d(5.0, 5.0);
  trial.u_min = -trial.u_max;
  const Eigen::MatrixXd u0 = campaign::copyInitialFeedforward(s, copy.scale, trial);
  EXPECT_EQ(u0.cols(), motionSampleCount(copy.scale, 1.8, 0.001));
}

TEST(Refinement, CopiesTheArmDidNotFollowAreNamed) {
  campaign::RefinementSettings rs;
  campaign::LearningOutcome o;
  o.motion_id = "q2_1";
  o.rms_mm = {3.0, 0.4};
  EXPECT_EQ(campaign::copyRejection(o, rs), "");
  o.clamped_feedforward_samples = 7;
  EXPECT_NE(campaign::copyRejection(o, rs).find("7 feedforward samples"), std::string::npos);
  o.clamped_feedforward_samples = 0;
  o.last_trial_saturation_samples = 3;
  EXPECT_NE(campaign::copyRejection(o, rs).find("drive clamped 3"), std::string::npos);
  o.last_trial_saturation_samples = 0;
  o.rms_mm = {0.4, 3.0};
  EXPECT_NE(campaign::copyRejection(o, rs).find("max_rms_mm"), std::string::npos);
  o.failure = "motion q2_1 trial 2 aborted: e-stop";
  EXPECT_EQ(campaign::copyRejection(o, rs), o.failure);
}

TEST(Refinement, ConfigurationErrorsNameTheKey) {
  const auto load = [](const std::string& yaml) {
    return campaign::RefinementSettings::fromConfig(config::Node::loadString(yaml, "test.yaml").child("refinement"));
  };
  EXPECT_EQ(load("refinement: {slowdowns: [[2.0, 1.5], [1.1]]}").rounds(), 2);
  EXPECT_EQ(load("refinement: {}").rounds(), 0);
  for (const char* bad : {"refinement: {slowdowns: [[0.9]]}", "refinement: {slowdowns: [[]]}",
                          "refinement: {trust_region: 0.5}", "refinement: {iterations: 0}",
                          "refinement: {slowdownz: [[2.0]]}"}) {
    try {
      load(bad);
      ADD_FAILURE() << bad;
    } catch (const config::ConfigError& e) {
      EXPECT_NE(std::string(e.what()).find("test.yaml"), std::string::npos) << e.what();
    }
  }
}

TEST(Report, CurrentFiguresCountPeakAndTimeBeyondAsymmetricLimits) {
  Eigen::MatrixXd u(2, 5);
  u << 0.5, 1.0, 1.2, -0.4, 0.0,   //
      -0.2, -0.6, 0.1, -0.9, 0.3;
  const Eigen::Vector2d lo(-1.0, -0.5), hi(1.0, 1.0);
  const campaign::CurrentFigures f = campaign::currentFigures(u, lo, hi, 0.001, 0.0);
  EXPECT_DOUBLE_EQ(f.peak_ratio(0), 1.2);
  EXPECT_DOUBLE_EQ(f.peak_ratio(1), 1.8);
  EXPECT_EQ(f.samples_over, 3);  // samples 1 (joint 2), 2 (joint 1), 3 (joint 2)
  EXPECT_DOUBLE_EQ(f.time_over_s, 0.003);
  const Eigen::VectorXd rough = campaign::roughness(u, 0.5 * u);
  EXPECT_DOUBLE_EQ(rough(0), 2.0);
  EXPECT_DOUBLE_EQ(rough(1), 2.0);
}

}  // namespace
