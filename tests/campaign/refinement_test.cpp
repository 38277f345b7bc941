// Refinement rounds (refinement.hpp) and the report's current figures,
// hermetic: signatures and patterns are synthesised, no plant.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>

#include "undertow/campaign/campaign.hpp"
#include "undertow/campaign/learning.hpp"
#include "undertow/campaign/refinement.hpp"
#include "undertow/campaign/report.hpp"
#include "undertow/config/node.hpp"
#include "undertow/math/reference_arm_dynamics.hpp"
#include "undertow/math/resampling.hpp"
#include "undertow/math/signature.hpp"
#include "../support/test_support.hpp"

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

// The peak over the limit of `truth`'s current along `plan`, at the control
// period (the figure the report's plan_true_peak_current_ratio is).
double truePeakRatio(const DynamicsSignature& truth, const Plan& plan, const PlannerLimits& limits) {
  const Eigen::MatrixXd u = synthesize(truth, campaign::planTimeScale(plan), 0.001);
  double worst = 0.0;
  for (Eigen::Index j = 0; j < u.rows(); ++j) {
    worst = std::max({worst, u.row(j).maxCoeff() / limits.u_max(j), u.row(j).minCoeff() / limits.u_min(j)});
  }
  return worst;
}

// The static correction (step 3') as a fixed-point iteration with exact copies:
// on the paper's path and arm (Table I in water, signatureFromModel, 5.85 N m/A), a
// learned signature with the errors extrapolation leaves (f2 -5 %, f3 +4 %,
// f4 -3 %, f1 +0.01 A) plans 1-2 % slow and above the limit on the plant;
// copies learned exactly (the plant's current held over each period,
// predictedCopyPattern of the truth) bring T to the plant's optimum and its
// current to the limit within a few rounds. The delta_f3 form (step 3) with
// the same exact copies is the comparison: its re-plans rescale the
// correction by (a_new / a_old)^2 and end 1.24 x above the limit (measured).
TEST(Refinement, StaticCorrectionWithExactCopiesConvergesToThePlantsOptimum) {
  campaign::CampaignSettings settings =
      campaign::CampaignSettings::loadFile(undertow::test::sourceDir() + "/config/campaign/paper.yaml");
  // The plain hold: with the bend pass T converges alike (0.99998) but the
  // samples at joint 1's two switches read 1.04-1.05 x (a point sample of a
  // current matched in its mean over the period, at a switch).
  settings.planner_options.bend_passes = 0;
  const JointPath base = campaign::makeBasePath(settings);
  DynamicsSignature truth = signatureFromModel(ReferenceArmDynamics(), base);  // [N m]
  for (Eigen::MatrixXd* f : {&truth.f1, &truth.f2, &truth.f3, &truth.f4}) *f /= 5.85;  // [A], paper_arm.yaml's motors
  DynamicsSignature learned = truth;
  learned.f1.array() += 0.01;
  learned.f2 *= 0.95;
  learned.f3 *= 1.04;
  learned.f4 *= 0.97;
  const Plan star = campaign::planWith(settings, truth, base);
  ASSERT_EQ(star.status, PlanStatus::Optimal) << star.message;

  campaign::RefinementSettings rs;
  rs.slowdowns = std::vector<std::vector<double>>(6, {1.0});
  rs.correction = campaign::RefinementSettings::Correction::Static;
  const auto rounds = [&](const campaign::RefinementSettings& how, std::vector<double>* T) {
    DynamicsSignature sig = learned;
    Plan plan = campaign::planWith(settings, sig, base);
    T->push_back(plan.duration_s);
    for (int r = 1; r <= 6; ++r) {
      const campaign::BasicMotion copy = campaign::slowedCopy(plan, 1.0, campaign::refinementMotionId(r, 0));
      const Eigen::Index M = motionSampleCount(copy.scale, base.grid.duration(), 0.001);
      const LearnedPattern exact{copy.scale, 0.001, campaign::predictedCopyPattern(truth, copy.scale, 0.001, M)};
      sig = campaign::refinedSignature(sig, {exact}, {1.0}, how);
      plan = campaign::planWith(settings, sig, base, campaign::refinementLambdaMin(plan, how));
      EXPECT_EQ(plan.status, PlanStatus::Optimal) << "round " << r << ": " << plan.message;
      if (plan.status != PlanStatus::Optimal) break;
      T->push_back(plan.duration_s);
    }
    return plan;
  };
  std::vector<double> T;
  const Plan refined = rounds(rs, &T);
  const double first = T.front() / star.duration_s, last = T.back() / star.duration_s;
  const double first_peak = truePeakRatio(truth, campaign::planWith(settings, learned, base), settings.planner_limits);
  const double peak = truePeakRatio(truth, refined, settings.planner_limits);
  EXPECT_GT(first, 1.01);           // the learned signature: slow ...
  EXPECT_GT(first_peak, 1.01);      // ... and above the limit on the plant
  EXPECT_LT(std::abs(last - 1.0), 1e-4) << "T_opt / T* " << first << " -> " << last;   // measured 0.99997
  // The copies match the current's mean over each period, the figure is its
  // value at the samples: they differ a little at the switches.
  EXPECT_LT(peak, 1.01) << "true peak " << first_peak << " -> " << peak;   // measured 1.0059
  EXPECT_LT(std::abs(T[T.size() - 1] - T[T.size() - 2]) / T.back(), 1e-3);  // settled: the 0.1 % rule stops

  campaign::RefinementSettings f3 = rs;
  f3.correction = campaign::RefinementSettings::Correction::F3;
  std::vector<double> T3;
  const Plan by_f3 = rounds(f3, &T3);
  const double f3_peak = truePeakRatio(truth, by_f3, settings.planner_limits);
  EXPECT_GT(f3_peak, 1.1) << "the delta_f3 form with exact copies: T_opt / T* " << T3.back() / star.duration_s;
}

// Step 3' leaves out the copy's edges and its switches: an error that is a
// constant 0.02 A becomes f1 + 0.02 where the copy is away from both, and
// nothing within the first edge; a spike next to a bang-bang switch of the
// prediction is interpolated away.
TEST(Refinement, StaticCorrectionSkipsTheCopysEdgesAndSwitches) {
  const DynamicsSignature previous = smoothSignature(1.0, 0.0);
  const campaign::BasicMotion copy = campaign::slowedCopy(fastPlan(), 1.0, "q1_1");
  const double period = 0.001;
  const Eigen::Index M = motionSampleCount(copy.scale, 1.8, period);
  const Eigen::MatrixXd predicted = campaign::predictedCopyPattern(previous, copy.scale, period, M);
  // The mean of the current over [k, k+1) periods (against 64 sub-steps).
  const Eigen::MatrixXd fine = synthesize(previous, copy.scale, period / 64);
  for (Eigen::Index k : {Eigen::Index(0), M / 3, M - 2}) {
    const Eigen::VectorXd mean = fine.middleCols(64 * k, 65).rowwise().sum() / 65.0;
    EXPECT_LT((predicted.col(k) - mean).cwiseAbs().maxCoeff(), 2e-4) << "sample " << k;
  }
  campaign::RefinementSettings rs;
  rs.correction = campaign::RefinementSettings::Correction::Static;
  rs.edge_start_s = 0.02;
  rs.edge_end_s = 0.02;
  LearnedPattern p{copy.scale, period, (predicted.array() + 0.02).matrix()};
  const DynamicsSignature c = campaign::refinedSignature(previous, {p}, {1.0}, rs);
  const Eigen::MatrixXd df1 = c.f1 - previous.f1;
  EXPECT_NEAR(df1(0, 90), 0.02, 1e-9);
  EXPECT_NEAR(df1(1, 90), 0.02, 1e-9);
  EXPECT_NEAR(df1(0, 0), 0.0, 1e-12);
  EXPECT_TRUE(c.f2 == previous.f2 && c.f3 == previous.f3 && c.f4 == previous.f4);

  // A prediction with a step (a switch) and a learned pattern that rings
  // around it: within the guard the error is interpolated from its sides.
  DynamicsSignature stepped = previous;
  for (int k = 100; k < stepped.grid.samples; ++k) stepped.f1(0, k) += 0.3;
  const Eigen::MatrixXd ps = campaign::predictedCopyPattern(stepped, copy.scale, period, M);
  Eigen::Index jump = 0;
  for (Eigen::Index k = 0; k + 1 < M; ++k) {
    if (ps(0, k + 1) - ps(0, k) > 0.1) jump = k;
  }
  ASSERT_GT(jump, 10);
  LearnedPattern ringing{copy.scale, period, ps};
  ringing.u(0, jump) -= 0.2;
  ringing.u(0, jump + 1) += 0.2;
  rs.edge_start_s = rs.edge_end_s = 0.0;
  rs.switch_guard_periods = 0;
  const double raw = (campaign::refinedSignature(stepped, {ringing}, {1.0}, rs).f1 - stepped.f1).cwiseAbs().maxCoeff();
  rs.switch_guard_periods = 2;
  const double guarded = (campaign::refinedSignature(stepped, {ringing}, {1.0}, rs).f1 - stepped.f1).cwiseAbs().maxCoeff();
  EXPECT_GT(raw, 0.005);  // measured 0.013 (the base grid averages the 2 ms spike)
  EXPECT_LT(guarded, 1e-12);
  EXPECT_THROW(campaign::refinedSignature(previous, {p}, {1.2}, rs), std::invalid_argument);
  EXPECT_THROW(campaign::refinedSignature(previous, {p, p}, {1.0, 1.1}, rs), std::invalid_argument);
}

// q_filter: correction. A trial that followed its reference exactly (e = 0)
// teaches nothing: with the Q filter on the correction only the next
// feedforward is u_0 itself, steps included; the classic law filters u_0 and
// rounds its step (the bang-bang switch a copy of a plan has).
TEST(Refinement, TheCopiesQFilterKeepsTheStepsOfU0) {
  campaign::CampaignSettings settings =
      campaign::CampaignSettings::loadFile(undertow::test::sourceDir() + "/config/campaign/paper.yaml");
  const JointPath base = campaign::makeBasePath(settings);
  const campaign::BasicMotion motion{"q1_1", TimeScale::uniform(0.3)};
  const int m = motionSampleCount(motion.scale, base.grid.duration(), settings.trial.period_s);
  Eigen::MatrixXd u0 = Eigen::MatrixXd::Constant(3, m, 0.4);
  u0.rightCols(m / 2).setConstant(-0.6);  // a switch mid-motion
  const auto next = [&](bool correction_only) {
    campaign::LearningSettings l = settings.learning;
    l.q_filter_correction_only = correction_only;
    campaign::MotionLearner learner(base, settings.arm, motion, settings.trial, l, u0);
    const gateway::TrialRequest& r = learner.nextRequest();
    gateway::TrialResult result;
    result.status = gateway::TrialStatus::Completed;
    result.period_s = r.period_s;
    result.samples_completed = static_cast<int>(r.q_ref.cols());
    result.q = r.q_ref;
    result.qd = r.qd_ref;
    result.u = r.u_ff;
    result.saturation_count = Eigen::VectorXi::Zero(3);
    EXPECT_TRUE(learner.absorb(result));
    return std::make_pair(Eigen::MatrixXd(learner.nextRequest().u_ff.middleCols(learner.dwellSamples(), m)),
                          learner.fingerprint());
  };
  const auto [kept, fingerprint_kept] = next(true);
  const auto [filtered, fingerprint_classic] = next(false);
  EXPECT_EQ((kept - u0).cwiseAbs().maxCoeff(), 0.0);
  EXPECT_GT((filtered - u0).cwiseAbs().maxCoeff(), 0.3);  // the 1 A step rounded by the 10 Hz filter
  EXPECT_NE(fingerprint_kept, fingerprint_classic);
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

// A copy's u_0 is the zero-order hold of the synthesised current (its mean
// over each period), and its rests hold the current at the copy's first and
// last instant. The paper arm's plan leaves rest at its limit: the current
// steps inside the first period, where the instant's value is the holding
// current. The learner's first trial applies exactly these.
TEST(Refinement, ACopyStartsFromThePeriodMeanAndHoldsTheRestCurrents) {
  campaign::CampaignSettings settings =
      campaign::CampaignSettings::loadFile(undertow::test::sourceDir() + "/config/campaign/paper.yaml");
  const JointPath base = campaign::makeBasePath(settings);
  DynamicsSignature s = signatureFromModel(ReferenceArmDynamics(), base);  // [N m]
  for (Eigen::MatrixXd* f : {&s.f1, &s.f2, &s.f3, &s.f4}) *f /= 5.85;  // [A], paper_arm.yaml's motors
  const Plan plan = campaign::planWith(settings, s, base);
  ASSERT_EQ(plan.status, PlanStatus::Optimal) << plan.message;
  const campaign::BasicMotion copy = campaign::slowedCopy(plan, 1.0, "q1_1");
  const campaign::TrialSettings& trial = settings.trial;
  const Eigen::MatrixXd u0 = campaign::copyInitialFeedforward(s, copy.scale, trial);
  const Eigen::MatrixXd instants = synthesize(s, copy.scale, trial.period_s);
  ASSERT_EQ(u0.cols(), instants.cols());
  EXPECT_EQ(u0, campaign::predictedCopyPattern(s, copy.scale, trial.period_s, instants.cols()));
  // against 64 sub-steps per period, by the rectangle rule
  const Eigen::MatrixXd fine = synthesize(s, copy.scale, trial.period_s / 64);
  double worst = 0.0;
  for (Eigen::Index k = 0; k + 1 < u0.cols(); ++k) {
    worst = std::max(worst, (u0.col(k) - fine.middleCols(64 * k, 64).rowwise().mean()).cwiseAbs().maxCoeff());
  }
  EXPECT_LT(worst, 0.02);
  // the first period: the plan leaves the holding current for its limit at once
  EXPECT_GT((u0.col(0) - instants.col(0)).cwiseAbs().maxCoeff(), 0.3);
  const Eigen::MatrixXd rest = campaign::copyRestFeedforward(s, copy.scale, trial);
  ASSERT_EQ(rest.rows(), 3);
  ASSERT_EQ(rest.cols(), 2);
  // the static current at the path's ends: at the start the first instant's,
  EXPECT_EQ(rest.col(0), s.f1.col(0));
  EXPECT_LT((rest.col(0) - instants.col(0)).cwiseAbs().maxCoeff(), 1e-9);
  // at the end not the last sample's: it falls before the end, still braking
  EXPECT_EQ(rest.col(1), s.f1.col(s.f1.cols() - 1));
  EXPECT_GT((rest.col(1) - instants.col(instants.cols() - 1)).cwiseAbs().maxCoeff(), 0.3);

  campaign::LearningSettings learning = settings.learning;
  learning.dwell_s = 0.01;
  const kinematics::Arm& arm = settings.arm;
  const campaign::MotionLearner learner(base, arm, copy, trial, learning, u0, rest);
  const Eigen::MatrixXd& u_ff = learner.nextRequest().u_ff;
  ASSERT_EQ(u_ff.cols(), u0.cols() + 20);
  for (int k = 0; k < 10; ++k) {
    EXPECT_EQ(u_ff.col(k), rest.col(0));
    EXPECT_EQ(u_ff.col(u_ff.cols() - 1 - k), rest.col(1));
  }
  EXPECT_EQ(u_ff.middleCols(10, u0.cols()), u0);
  EXPECT_THROW(campaign::MotionLearner(base, arm, copy, trial, learning, u0, rest.leftCols(1)), std::invalid_argument);
  EXPECT_THROW(campaign::MotionLearner(base, arm, copy, trial, learning, Eigen::MatrixXd(), rest),
               std::invalid_argument);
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
  // the MuJoCo plant's copy with the static correction (README): the ILC
  // learned the noise, the round goes back
  o.rms_mm = {0.593, 0.628, 0.645, 0.638};
  const std::string noise = campaign::copyRejection(o, rs);
  EXPECT_NE(noise.find("max_rms_ratio 0.8 x the first trial's 0.593 mm"), std::string::npos) << noise;
  o.rms_mm = {0.593, 0.47};  // 0.79 x
  EXPECT_EQ(campaign::copyRejection(o, rs), "");
  o.rms_mm = {0.593};        // one trial: nothing to compare
  EXPECT_EQ(campaign::copyRejection(o, rs), "");
  o.failure = "motion q2_1 trial 2 aborted: e-stop";
  EXPECT_EQ(campaign::copyRejection(o, rs), o.failure);
}

TEST(Refinement, ConfigurationErrorsNameTheKey) {
  const auto load = [](const std::string& yaml) {
    return campaign::RefinementSettings::fromConfig(config::Node::loadString(yaml, "test.yaml").child("refinement"));
  };
  EXPECT_EQ(load("refinement: {slowdowns: [[2.0, 1.5], [1.1]]}").rounds(), 2);
  EXPECT_EQ(load("refinement: {}").rounds(), 0);
  const campaign::RefinementSettings st = load(
      "refinement: {slowdowns: [[1.0], [1.0]], correction: static, q_filter: correction, copy_edges_s: [0.001, 0.002],"
      " switch_guard_periods: 4, switch_jump_A: 0.04}");
  EXPECT_EQ(st.correction, campaign::RefinementSettings::Correction::Static);
  EXPECT_TRUE(st.q_filter_correction_only);
  EXPECT_DOUBLE_EQ(st.edge_start_s, 0.001);
  EXPECT_DOUBLE_EQ(st.edge_end_s, 0.002);
  EXPECT_EQ(st.switch_guard_periods, 4);
  EXPECT_DOUBLE_EQ(st.switch_jump_A, 0.04);
  for (const char* bad : {"refinement: {slowdowns: [[0.9]]}", "refinement: {slowdowns: [[]]}",
                          "refinement: {trust_region: 0.5}", "refinement: {iterations: 0}",
                          "refinement: {slowdownz: [[2.0]]}",
                          "refinement: {slowdowns: [[1.2]], correction: static}",
                          "refinement: {slowdowns: [[1.0, 1.0]], correction: static}",
                          "refinement: {correction: inertial}", "refinement: {q_filter: both}",
                          "refinement: {slowdowns: [[1.0]], correction: static, copy_edges_s: [0.001]}",
                          "refinement: {slowdowns: [[1.0]], correction: static, copy_edges_s: [0.001, -1]}",
                          "refinement: {slowdowns: [[1.0]], correction: static, switch_guard_periods: -1}",
                          "refinement: {slowdowns: [[1.0]], correction: static, switch_jump_A: 0}",
                          "refinement: {slowdowns: [[2.0]], switch_guard_periods: 4}",
                          "refinement: {max_rms_ratio: 0}", "refinement: {max_rms_ratio: .nan}"}) {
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
