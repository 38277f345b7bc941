// IDL <-> core conversions: round trips, element order, size/NaN refusal.

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "undertow/dds_runtime/conversions.hpp"
#ifdef UNDERTOW_HAVE_GATEWAY_CORE
#include "undertow/dds_runtime/conversions_gateway.hpp"
#endif
#ifdef UNDERTOW_HAVE_DDS_CAMPAIGN
#include "undertow/dds_runtime/campaign_conversions.hpp"
#endif

namespace undertow::dds {
namespace {

Eigen::MatrixXd sampleMatrix(int rows, int cols, double seed) {
  Eigen::MatrixXd m(rows, cols);
  for (int j = 0; j < rows; ++j)
    for (int k = 0; k < cols; ++k) m(j, k) = std::sin(seed + 1.7 * j + 0.01 * k) * (1 + j);
  return m;
}

TEST(DdsConversions, MatrixIsColumnMajorJointsBySamples) {
  const Eigen::MatrixXd m = sampleMatrix(3, 7, 0.3);
  const idl::Matrix im = toIdl(m);
  ASSERT_EQ(im.rows(), 3u);
  ASSERT_EQ(im.cols(), 7u);
  for (int j = 0; j < 3; ++j)
    for (int k = 0; k < 7; ++k) EXPECT_EQ(im.data()[static_cast<std::size_t>(k * 3 + j)], m(j, k));
  EXPECT_EQ(toEigen(im, "m"), m);
}

TEST(DdsConversions, MatrixOfWrongSizeOrNanIsRefusedNamingTheField) {
  idl::Matrix im = toIdl(sampleMatrix(3, 5, 0.0));
  im.data().pop_back();
  try {
    toEigen(im, "TrialRequest.feedforward_A");
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "TrialRequest.feedforward_A: 3 x 5 needs 15 values, got 14");
  }
  im = toIdl(sampleMatrix(3, 5, 0.0));
  im.data()[3 * 2 + 1] = std::nan("");
  EXPECT_EQ(checkMatrix(im, "x"), "x: non-finite value at joint 1, sample 2");
  EXPECT_EQ(checkMatrix(toIdl(sampleMatrix(3, 5, 0.0)), "x", 2), "x: expected 2 rows (joints), got 3");
}

TEST(DdsConversions, SignatureRoundTrip) {
  DynamicsSignature s;
  s.grid.dt = 0.0025;
  s.grid.samples = 721;
  s.f1 = sampleMatrix(3, 721, 0.1);
  s.f2 = sampleMatrix(3, 721, 0.2);
  s.f3 = sampleMatrix(3, 721, 0.3);
  s.f4 = sampleMatrix(3, 721, 0.4);
  s.condition_number = 12.5;
  const idl::DynamicsSignature is = toIdl(s, "paper");
  EXPECT_EQ(check(is), "");
  const DynamicsSignature back = toCore(is);
  EXPECT_EQ(back.grid.dt, s.grid.dt);
  EXPECT_EQ(back.grid.samples, s.grid.samples);
  EXPECT_EQ(back.f1, s.f1);
  EXPECT_EQ(back.f2, s.f2);
  EXPECT_EQ(back.f3, s.f3);
  EXPECT_EQ(back.f4, s.f4);
  EXPECT_EQ(back.condition_number, 12.5);

  idl::DynamicsSignature bad = is;
  bad.f3_A(toIdl(sampleMatrix(3, 720, 0.3)));
  EXPECT_EQ(check(bad), "DynamicsSignature.f3_A: expected 721 columns (samples), got 720");
  EXPECT_THROW(toCore(bad), std::invalid_argument);
}

TEST(DdsConversions, PlanRoundTripAndLimits) {
  Plan p;
  p.grid.dt = 0.0025;
  p.grid.samples = 11;
  p.lambda = Eigen::VectorXd::LinSpaced(11, 0.5, 0.9);
  p.dlambda = Eigen::VectorXd::Constant(11, 0.2);
  p.u = sampleMatrix(3, 11, 2.0);
  p.duration_s = 1.28;
  p.status = PlanStatus::Optimal;
  p.message = "optimal";
  p.worst_margin_fine = 0.01;
  p.solve_time_ms = 0.7;
  const idl::Plan ip = toIdl(p, 9);
  EXPECT_EQ(check(ip), "");
  EXPECT_EQ(ip.infeasible_joint(), -1);
  const Plan back = toCore(ip);
  EXPECT_EQ(back.lambda, p.lambda);
  EXPECT_EQ(back.dlambda, p.dlambda);
  EXPECT_EQ(back.u, p.u);
  EXPECT_EQ(back.duration_s, 1.28);
  EXPECT_EQ(back.status, PlanStatus::Optimal);
  EXPECT_EQ(back.bend.size(), 0);
  EXPECT_TRUE(ip.x_bend().empty());
  // A bent plan (planner.bend_passes > 0) keeps its bends (Plan.x_bend), so
  // the supervisor executes the planner's model (campaign::planTimeScale).
  Plan bent = p;
  bent.bend = Eigen::VectorXd::Zero(10);
  bent.bend(3) = 1e-3;
  bent.bend(7) = -2e-3;
  const idl::Plan ib = toIdl(bent, 9);
  EXPECT_EQ(check(ib), "");
  const Plan bent_back = toCore(ib);
  EXPECT_EQ(bent_back.bend, bent.bend);
  auto scaleOf = [](const Plan& q) {  // as campaign::planTimeScale executes it
    return TimeScale::fromSquaredSpeedSamples(q.grid, q.lambda.array().square().inverse().matrix(), q.bend);
  };
  const TimeScale sent = scaleOf(bent), received = scaleOf(bent_back);
  for (double t : {0.0081, 0.0188, 0.0249}) EXPECT_EQ(received.r(t), sent.r(t)) << t;
  EXPECT_NE(received.r(0.0188), scaleOf(p).r(0.0188)) << "the bend of interval 7 moves r";
  idl::Plan wrong = ib;
  wrong.x_bend({1e-3, 2e-3});
  EXPECT_EQ(check(wrong), "Plan.x_bend (one per interval): expected 10 values, got 2");
  wrong.x_bend(std::vector<double>(10, 0.0));
  wrong.x_bend()[4] = -40.0;  // x = 1/lambda^2 ~ 2.5 there: bent below 0
  EXPECT_NE(check(wrong).find("Plan.x_bend: bend"), std::string::npos) << check(wrong);
  EXPECT_NE(check(wrong).find("interval 4"), std::string::npos) << check(wrong);
  EXPECT_THROW((void)toCore(wrong), std::invalid_argument);

  Plan inf;
  inf.status = PlanStatus::Infeasible;
  inf.duration_s = std::nan("");
  inf.infeasible_joint = 2;
  inf.infeasible_time_s = 0.9;
  inf.message = "joint 3 at t = 0.9 s";
  const idl::Plan iinf = toIdl(inf, 10);
  EXPECT_EQ(iinf.status(), idl::PLAN_INFEASIBLE);
  EXPECT_EQ(iinf.infeasible_joint(), 2);
  EXPECT_EQ(iinf.infeasible_time_s(), 0.9);
  EXPECT_EQ(check(iinf), "");  // a failed plan is a valid sample
  EXPECT_EQ(toCore(iinf).status, PlanStatus::Infeasible);

  idl::PlanRequest req;
  req.current_min_A({-1, -1, -1});
  req.current_max_A({1, 1, 1});
  req.lambda_max(4.0);
  const PlannerLimits l = toCore(req);
  EXPECT_EQ(l.u_max.size(), 3);
  EXPECT_FALSE(l.joint_velocity_max.has_value());
  EXPECT_TRUE(std::isinf(l.x_start_max));  // 0 = no bound
  EXPECT_EQ(l.u_min_path.size(), 0);
  // Asymmetric, per-sample and end-speed limits reach the core.
  idl::PlanRequest more = req;
  more.current_min_A({-0.4, -1, -1});
  more.current_max_path_A(toIdl(Eigen::MatrixXd::Constant(3, 7, 0.8)));
  more.x_start_min(0.25);
  more.x_start_max(0.25);
  more.x_end_max(2.0);
  const PlannerLimits m = toCore(more);
  EXPECT_EQ(m.u_min(0), -0.4);
  EXPECT_EQ(m.u_max_path.cols(), 7);
  EXPECT_EQ(m.x_start_min, 0.25);
  EXPECT_EQ(m.x_start_max, 0.25);
  EXPECT_EQ(m.x_end_max, 2.0);
  more.current_max_path_A(toIdl(Eigen::MatrixXd::Constant(2, 7, 0.8)));
  EXPECT_NE(check(more).find("PlanRequest.current_max_path_A"), std::string::npos) << check(more);
  more.current_max_path_A(idl::Matrix());
  more.x_end_min(3.0);
  EXPECT_NE(check(more).find("PlanRequest.x_end"), std::string::npos) << check(more);
  // Planner options: subdivision 0 keeps the config's, the rate limit 0 = none.
  PlannerOptions base;
  base.subdivision = 3;
  EXPECT_EQ(toCore(req, base).subdivision, 3);
  EXPECT_TRUE(std::isinf(toCore(req, base).current_rate_max));
  idl::PlanRequest opts = req;
  opts.subdivision(6);
  opts.current_rate_max_A_s(250.0);
  EXPECT_EQ(toCore(opts, base).subdivision, 6);
  EXPECT_EQ(toCore(opts, base).current_rate_max, 250.0);
  opts.subdivision(65);
  EXPECT_NE(check(opts).find("PlanRequest.subdivision"), std::string::npos) << check(opts);
  EXPECT_THROW(toCore(opts, base), std::invalid_argument);
  opts.subdivision(0);
  opts.current_rate_max_A_s(-1.0);
  EXPECT_NE(check(opts).find("PlanRequest.current_rate_max_A_s"), std::string::npos) << check(opts);
  opts.current_rate_max_A_s(std::numeric_limits<double>::quiet_NaN());
  EXPECT_NE(check(opts).find("PlanRequest.current_rate_max_A_s"), std::string::npos) << check(opts);
  // Bend passes: -1 keeps the config's, 0..4 are the request's.
  opts.current_rate_max_A_s(0.0);
  base.bend_passes = 2;
  opts.bend_passes(-1);
  EXPECT_EQ(toCore(opts, base).bend_passes, 2);
  opts.bend_passes(0);
  EXPECT_EQ(toCore(opts, base).bend_passes, 0);
  opts.bend_passes(1);
  EXPECT_EQ(toCore(opts, base).bend_passes, 1);
  for (int bad : {-2, 5}) {
    opts.bend_passes(bad);
    EXPECT_NE(check(opts).find("PlanRequest.bend_passes: expected 0..4"), std::string::npos) << check(opts);
  }
  // A rate limit plans without bends: with bend passes, asked for or the
  // config's (-1), the request is refused, not planned without them.
  opts.current_rate_max_A_s(250.0);
  opts.bend_passes(1);
  EXPECT_NE(check(opts).find("PlanRequest.bend_passes: expected 0 with current_rate_max_A_s"), std::string::npos)
      << check(opts);
  EXPECT_THROW(toCore(opts, base), std::invalid_argument);
  opts.bend_passes(-1);
  EXPECT_EQ(check(opts), "");  // the config's passes are not known here
  EXPECT_NE(check(opts, base).find("campaign config's planner.bend_passes = 2"), std::string::npos)
      << check(opts, base);
  EXPECT_THROW(toCore(opts, base), std::invalid_argument);
  base.bend_passes = 0;
  EXPECT_EQ(check(opts, base), "");
  EXPECT_EQ(toCore(opts, base).current_rate_max, 250.0);
  EXPECT_EQ(toCore(opts, base).bend_passes, 0);
  opts.bend_passes(0);
  base.bend_passes = 2;
  EXPECT_EQ(check(opts, base), "");
  EXPECT_EQ(toCore(opts, base).bend_passes, 0);
  req.current_max_A({1, -2, 1});
  EXPECT_EQ(check(req), "PlanRequest: joint 1 needs current_min_A < current_max_A");
}

TEST(DdsConversions, TimeScalesBecomeTheCoreScales) {
  // The paper's r4 = t + t^2/5: T4 = r4(1.8) = 2.448 s, lambda4 = 1 + 0.4 t.
  const TimeScale r4 = toCore(polynomialTimeScale({0.0, 1.0, 0.2}), "ts");
  EXPECT_NEAR(r4.r(1.8), 2.448, 1e-12);
  EXPECT_NEAR(r4.lambda(1.0), 1.4, 1e-12);
  EXPECT_NEAR(r4.dlambda(0.3), 0.4, 1e-12);

  BaseGrid g;
  g.dt = 0.1;
  g.samples = 11;
  const Eigen::VectorXd lambda = Eigen::VectorXd::Constant(11, 2.0);
  const TimeScale sampled = toCore(sampledTimeScale(g, lambda), "ts");
  EXPECT_NEAR(sampled.r(1.0), 2.0, 1e-12);
  idl::TimeScale bad = sampledTimeScale(g, Eigen::VectorXd::Constant(10, 2.0));
  EXPECT_THROW(toCore(bad, "ts"), std::invalid_argument);
}

TEST(DdsConversions, UniformAndPolynomialScalesAreReadBackBitForBit) {
  // A basic motion's scale goes as it is configured: the signature a service
  // recovers is then the in-process one to the last bit (a SAMPLED copy of
  // uniform(3) differs in r and r^-1 at most points).
  const BaseGrid g = paperGrid(0.0025, 1.8);
  for (const TimeScale& ts : {TimeScale::uniform(3.0), TimeScale::polynomial({0.0, 1.0, 0.2})}) {
    const TimeScale back = toCore(toIdl(ts, g), "ts");
    EXPECT_EQ(back.kind(), ts.kind()) << ts.describe();
    const double T = ts.motionDuration(g.duration());
    for (int m = 0; m <= 100; ++m) {
      const double t = g.duration() * m / 100.0, s = T * m / 100.0;
      EXPECT_EQ(back.r(t), ts.r(t));
      EXPECT_EQ(back.lambda(t), ts.lambda(t));
      EXPECT_EQ(back.baseTime(s), ts.baseTime(s));
    }
  }
  idl::TimeScale bad = toIdl(TimeScale::uniform(2.0), g);
  bad.r_coefficients({0.0, -1.0});
  EXPECT_THROW(toCore(bad, "ts"), std::invalid_argument);
}

// A squared-speed scale (a plan, a slowed copy) crosses exactly, with its
// bends (planner.bend_passes) when it has them; a bend list of the wrong
// size or one that makes x <= 0 is refused, naming the field.
TEST(DdsConversions, SquaredSpeedScalesCrossWithTheirBends) {
  BaseGrid g;
  g.dt = 0.01;
  g.samples = 21;
  const Eigen::VectorXd x = Eigen::VectorXd::LinSpaced(g.samples, 0.8, 3.0);
  Eigen::VectorXd bend = Eigen::VectorXd::Zero(g.samples - 1);
  bend(5) = 0.1;
  bend(12) = -0.2;
  for (bool bent : {false, true}) {
    const TimeScale ts = bent ? TimeScale::fromSquaredSpeedSamples(g, x, bend) : TimeScale::fromSquaredSpeedSamples(g, x);
    const idl::TimeScale sent = squaredSpeedTimeScale(ts);
    EXPECT_EQ(sent.squared_speed_bend().size(), bent ? bend.size() : 0u);
    const TimeScale back = toCore(sent, "ts");
    EXPECT_EQ(back.squaredSpeedSamples(), x);
    EXPECT_EQ(back.squaredSpeedBend().size(), bent ? bend.size() : 0);
    for (double t : {0.023, 0.055, 0.124, 0.2}) {
      EXPECT_EQ(back.r(t), ts.r(t)) << t;
      EXPECT_EQ(back.lambda(t), ts.lambda(t)) << t;
    }
  }
  idl::LearnedPattern p;
  p.motion_id("q1_1");
  p.period_s(0.001);
  p.pattern_A(toIdl(sampleMatrix(3, 10, 1.0)));
  p.time_scale(squaredSpeedTimeScale(TimeScale::fromSquaredSpeedSamples(g, x, bend)));
  EXPECT_EQ(check(p), "");
  p.time_scale().squared_speed_bend({0.1});
  EXPECT_EQ(check(p), "LearnedPattern.time_scale.squared_speed_bend (one per interval): expected 20 values, got 1");
  p.time_scale().squared_speed_bend(std::vector<double>(20, 0.0));
  p.time_scale().squared_speed_bend()[3] = -10.0;
  EXPECT_NE(check(p).find("bend[3]"), std::string::npos) << check(p);
}

TEST(DdsConversions, FailedSignatureIsAcceptedEmptyAndRefusedAsACoreSignature) {
  idl::DynamicsSignature s;
  s.failure("two copies with the same factor");
  EXPECT_EQ(check(s), "");
  EXPECT_THROW(toCore(s), std::invalid_argument);
  s.failure("");
  EXPECT_NE(check(s), "");  // no joints
}

TEST(DdsConversions, LearnedPatternToCore) {
  idl::LearnedPattern p;
  p.motion_id("r2");
  p.time_scale(polynomialTimeScale({0.0, 3.0}));
  p.period_s(0.001);
  p.pattern_A(toIdl(sampleMatrix(3, 5401, 0.5)));
  p.learning_curve_rms_mm({10.0, 5.0, 1.0});
  EXPECT_EQ(check(p), "");
  const LearnedPattern core = toCore(p);
  EXPECT_NEAR(core.scale.r(1.8), 5.4, 1e-12);
  EXPECT_EQ(core.period, 0.001);
  EXPECT_EQ(core.u, sampleMatrix(3, 5401, 0.5));
  p.learning_curve_rms_mm({10.0, std::nan("")});
  EXPECT_NE(check(p), "");
  // A time scale the core refuses is refused by check() too (found by
  // tests/fuzz/idl_fuzz: check() accepted r(t) = 2.5 + t, toCore threw).
  p.learning_curve_rms_mm({10.0});
  p.time_scale(polynomialTimeScale({2.5, 1.0}));
  EXPECT_NE(check(p).find("r(0)"), std::string::npos) << check(p);
  idl::SynthesisRequest r;
  r.period_s(0.001);
  r.time_scale(polynomialTimeScale({2.5, 1.0}));
  EXPECT_NE(check(r).find("SynthesisRequest.time_scale"), std::string::npos) << check(r);
}

#ifdef UNDERTOW_HAVE_GATEWAY_CORE
TEST(DdsConversions, TrialRequestAndResultRoundTrip) {
  gateway::TrialRequest r;
  r.period_s = 0.001;
  r.q_ref = sampleMatrix(3, 50, 0.1);
  r.qd_ref = sampleMatrix(3, 50, 0.2);
  r.u_ff = sampleMatrix(3, 50, 0.3) * 0.1;
  r.kp = Eigen::Vector3d(10, 20, 30);
  r.kd = Eigen::Vector3d(1, 2, 3);
  r.u_min = Eigen::Vector3d::Constant(-1);
  r.u_max = Eigen::Vector3d::Constant(1);
  r.q_min = Eigen::Vector3d::Constant(-3);
  r.q_max = Eigen::Vector3d::Constant(3);
  r.qd_max = Eigen::Vector3d::Constant(5);
  r.policy = gateway::SaturationPolicy::Abort;
  const idl::TrialRequest ir = toIdl(r, 7, "r3", "ilc");
  EXPECT_EQ(check(ir), "");
  const gateway::TrialRequest back = toCore(ir);
  EXPECT_EQ(back.q_ref, r.q_ref);
  EXPECT_EQ(back.qd_ref, r.qd_ref);
  EXPECT_EQ(back.u_ff, r.u_ff);
  EXPECT_EQ(back.kp, r.kp);
  EXPECT_EQ(back.kd, r.kd);
  EXPECT_EQ(back.qd_max, r.qd_max);
  EXPECT_EQ(back.policy, gateway::SaturationPolicy::Abort);

  idl::TrialRequest short_kp = ir;
  short_kp.kp_A_per_rad({1.0, 2.0});
  EXPECT_EQ(check(short_kp), "TrialRequest.kp_A_per_rad: expected 3 values, got 2");

  gateway::TrialResult res;
  res.status = gateway::TrialStatus::Aborted;
  res.reason = "joint 2 velocity limit";
  res.period_s = 0.001;
  res.samples_completed = 20;
  res.q = Eigen::MatrixXd::Constant(3, 50, std::nan(""));
  res.q.leftCols(20) = sampleMatrix(3, 20, 0.7);
  res.qd = res.q;
  res.u = res.q;
  res.saturation_count.resize(3);
  res.saturation_count << 0, 4, 1;
  res.rms_joint_error_rad = 0.01;
  const idl::TrialResult ires = toIdl(res, 7, "r3");
  EXPECT_EQ(check(ires), "");  // NaN tail not sent
  EXPECT_EQ(ires.q_rad().cols(), 20u);
  const gateway::TrialResult rb = toCore(ires);
  EXPECT_EQ(rb.status, gateway::TrialStatus::Aborted);
  EXPECT_EQ(rb.reason, res.reason);
  EXPECT_EQ(rb.q, res.q.leftCols(20));
  EXPECT_EQ(rb.saturation_count, res.saturation_count);
  EXPECT_EQ(rb.rms_joint_error_rad, 0.01);
}
#endif

#ifdef UNDERTOW_HAVE_DDS_CAMPAIGN
/// An optimal plan at constant lambda on a small grid (slowedCopy needs one).
Plan constantPlan(double lambda) {
  Plan p;
  p.status = PlanStatus::Optimal;
  p.grid.dt = 0.1;
  p.grid.samples = 11;
  p.lambda = Eigen::VectorXd::Constant(11, lambda);
  p.dlambda = Eigen::VectorXd::Zero(11);
  p.duration_s = lambda * 1.0;
  return p;
}

TEST(DdsConversions, RefinementRequestRoundTripsAndBadFieldsAreNamed) {
  const Plan plan = constantPlan(0.5);
  campaign::RefinementCopy copy;
  copy.slowdown = 1.25;
  copy.motion = campaign::slowedCopy(plan, copy.slowdown, campaign::refinementMotionId(1, 0));
  copy.u0 = sampleMatrix(3, 626, 0.3);
  copy.u0_rest = sampleMatrix(3, 2, 0.1);
  campaign::RefinementSettings rs;
  rs.iterations = 5;
  rs.average_last = 2;
  rs.q_cutoff_hz = 8.0;
  const idl::RefinementRequest r = toIdl({copy}, 1, 77, plan.grid, rs);
  ASSERT_EQ(check(r), "");
  EXPECT_EQ(r.motions()[0].motion_id(), "q1_1");
  const std::vector<campaign::RefinementCopy> back = toCore(r);
  ASSERT_EQ(back.size(), 1u);
  EXPECT_EQ(back[0].motion.id, "q1_1");
  EXPECT_EQ(back[0].slowdown, 1.25);
  EXPECT_EQ(back[0].u0, copy.u0);
  EXPECT_EQ(back[0].u0_rest, copy.u0_rest);
  for (int m = 0; m <= 20; ++m) EXPECT_EQ(back[0].motion.scale.r(0.05 * m), copy.motion.scale.r(0.05 * m));
  const campaign::RefinementSettings rs_back = toCore(r, campaign::RefinementSettings{});
  EXPECT_EQ(rs_back.iterations, 5);
  EXPECT_EQ(rs_back.average_last, 2);
  EXPECT_EQ(rs_back.q_cutoff_hz, 8.0);

  idl::RefinementRequest bad = r;
  bad.motions()[0].slowdown(0.9);
  EXPECT_NE(check(bad).find("motions[0].slowdown"), std::string::npos) << check(bad);
  bad = r;
  bad.motions()[0].initial_feedforward_A().data()[7] = std::nan("");
  EXPECT_NE(check(bad).find("motions[0].initial_feedforward_A"), std::string::npos) << check(bad);
  bad = r;
  bad.motions()[0].rest_feedforward_A(idl::Matrix{});
  EXPECT_NE(check(bad).find("motions[0].rest_feedforward_A: expected 3 rows"), std::string::npos) << check(bad);
  bad = r;
  bad.motions()[0].rest_feedforward_A().data()[5] = std::nan("");
  EXPECT_NE(check(bad).find("motions[0].rest_feedforward_A: non-finite"), std::string::npos) << check(bad);
  bad = r;
  bad.average_last(6);
  EXPECT_NE(check(bad).find("average_last"), std::string::npos) << check(bad);
  bad = r;
  bad.motions().clear();
  EXPECT_NE(check(bad), "");
  EXPECT_THROW(toCore(bad), std::invalid_argument);
}

TEST(DdsConversions, SignatureRequestNeedsOneFactorPerCopyAndAValidPrevious) {
  EXPECT_EQ(check(basicSignatureRequest({"r1", "r2", "r3", "r4"}, 77)), "");
  DynamicsSignature previous;
  previous.grid = constantPlan(0.5).grid;
  previous.f1 = previous.f2 = previous.f3 = previous.f4 = sampleMatrix(3, 11, 0.1);
  campaign::RefinementCopy a, b;
  a.motion.id = "q1_1";
  a.slowdown = 1.1;
  b.motion.id = "q1_2";
  b.slowdown = 1.3;
  const idl::SignatureRequest r = toIdl({a, b}, 1, 77, previous, Eigen::VectorXd::Constant(11, 0.4));
  ASSERT_EQ(check(r), "");
  EXPECT_EQ(r.motion_ids(), (std::vector<std::string>{"q1_1", "q1_2"}));
  EXPECT_EQ(r.slowdowns(), (std::vector<double>{1.1, 1.3}));
  idl::SignatureRequest bad = r;
  bad.slowdowns({1.1});
  EXPECT_NE(check(bad).find("slowdowns"), std::string::npos);
  bad = r;
  bad.lambda_min_samples({0.4, 0.4});
  EXPECT_NE(check(bad).find("lambda_min_samples"), std::string::npos);
  bad = r;
  bad.previous().failure("x");
  EXPECT_NE(check(bad).find("previous"), std::string::npos);
}
#endif

}  // namespace
}  // namespace undertow::dds

namespace {

TEST(DdsConversions, CampaignControlAndHealthSamplesAreChecked) {
  using namespace undertow;
  idl::CampaignCommand c;
  c.kind(idl::CAMPAIGN_ESTOP);
  c.issuer("operator");
  EXPECT_EQ(dds::check(c), "");
  c.kind(static_cast<idl::CampaignCommandKind>(7));
  EXPECT_NE(dds::check(c).find("CampaignCommand.kind"), std::string::npos);
  c.kind(idl::CAMPAIGN_START);
  c.note(std::string(dds::kMaxTextBytes + 1, 'x'));
  EXPECT_NE(dds::check(c).find("CampaignCommand.note"), std::string::npos);

  idl::Heartbeat h;
  h.service("gateway");
  h.state(idl::HEALTH_OK);
  EXPECT_EQ(dds::check(h), "");
  h.service("");
  EXPECT_NE(dds::check(h).find("Heartbeat.service"), std::string::npos);
  h.service("gateway");
  h.state(static_cast<idl::HealthState>(99));
  EXPECT_NE(dds::check(h).find("Heartbeat.state"), std::string::npos);
  h.state(idl::HEALTH_OK);
  h.activity(static_cast<idl::ServiceActivity>(7));
  EXPECT_NE(dds::check(h).find("Heartbeat.activity"), std::string::npos);
  h.activity(idl::ACTIVITY_IDLE);
  h.error(static_cast<idl::ServiceError>(42));
  EXPECT_NE(dds::check(h).find("Heartbeat.error"), std::string::npos);

  idl::CampaignReport r;
  r.campaign_id(1);
  r.t_opt_s(std::nan(""));  // not known yet
  EXPECT_EQ(dds::check(r), "");
  r.t_opt_s(INFINITY);
  EXPECT_NE(dds::check(r).find("CampaignReport.t_opt_s"), std::string::npos);
  r.t_opt_s(-1.0);
  EXPECT_NE(dds::check(r).find("CampaignReport.t_opt_s"), std::string::npos);
  r.t_opt_s(0.5);
  r.stage(static_cast<idl::CampaignStage>(static_cast<int>(idl::STAGE_REFUSED) + 1));
  EXPECT_NE(dds::check(r).find("CampaignReport.stage"), std::string::npos);
}

}  // namespace

#if defined(UNDERTOW_HAVE_GATEWAY_CORE) && defined(UNDERTOW_HAVE_DDS_CAMPAIGN)
namespace undertow::dds {
namespace {

// Every enumerator of an enum with a core twin converts both ways, one to
// one, and keeps its position (the orders agree; TrialStatus is persisted).
template <class Core, class Idl>
void expectOneToOne(int core_count, int idl_count) {
  ASSERT_EQ(core_count, idl_count);
  for (int i = 0; i < core_count; ++i) {
    const Core c = static_cast<Core>(i);
    const Idl w = toIdl(c);
    EXPECT_EQ(static_cast<int>(w), i) << "enumerator " << i;
    EXPECT_EQ(toCore(w), c) << "enumerator " << i;
  }
}

TEST(DdsConversions, EnumsWithACoreTwinConvertOneToOneInTheSameOrder) {
  expectOneToOne<gateway::TrialStatus, idl::TrialStatus>(static_cast<int>(gateway::TrialStatus::Failed) + 1,
                                                         static_cast<int>(idl::TRIAL_FAILED) + 1);
  expectOneToOne<gateway::OperatorHold, idl::OperatorHold>(static_cast<int>(gateway::OperatorHold::Estop) + 1,
                                                           static_cast<int>(idl::OPERATOR_HOLD_ESTOP) + 1);
  expectOneToOne<campaign::HealthState, idl::HealthState>(static_cast<int>(campaign::HealthState::Stopping) + 1,
                                                          static_cast<int>(idl::HEALTH_STOPPING) + 1);
  expectOneToOne<campaign::ServiceActivity, idl::ServiceActivity>(
      static_cast<int>(campaign::ServiceActivity::Working) + 1, static_cast<int>(idl::ACTIVITY_WORKING) + 1);
  expectOneToOne<campaign::ServiceError, idl::ServiceError>(static_cast<int>(campaign::ServiceError::PeersSilent) + 1,
                                                            static_cast<int>(idl::SERVICE_ERROR_PEERS_SILENT) + 1);
  expectOneToOne<campaign::CampaignStage, idl::CampaignStage>(static_cast<int>(campaign::CampaignStage::Refused) + 1,
                                                              static_cast<int>(idl::STAGE_REFUSED) + 1);
  expectOneToOne<campaign::CampaignFailure, idl::CampaignFailure>(
      static_cast<int>(campaign::CampaignFailure::Stopped) + 1, static_cast<int>(idl::CAMPAIGN_FAILURE_STOPPED) + 1);
  // The core TrialStatus values are persisted (records.cpp) and fixed.
  EXPECT_EQ(static_cast<int>(gateway::TrialStatus::Completed), 0);
  EXPECT_EQ(static_cast<int>(gateway::TrialStatus::Failed), 3);
  // PlanStatus: the three core statuses in the IDL's order; PLAN_ERROR (bad input) has no twin.
  for (PlanStatus s : {PlanStatus::Optimal, PlanStatus::Infeasible, PlanStatus::Unbounded}) {
    EXPECT_EQ(static_cast<int>(toIdl(s)), static_cast<int>(s));
    EXPECT_EQ(toCore(toIdl(s)), s);
  }
  EXPECT_EQ(toCore(idl::PLAN_ERROR), PlanStatus::Infeasible);
}

TEST(DdsConversions, AFailedTrialIsSentAsFailedAndCheckedStatusesAreKnown) {
  gateway::TrialResult failed;
  failed.status = gateway::TrialStatus::Failed;
  failed.reason = "backend 'bpl' is not active (state error)";
  const idl::TrialResult sent = toIdl(failed, 9, "r3");
  EXPECT_EQ(sent.status(), idl::TRIAL_FAILED);
  EXPECT_EQ(sent.motion_id(), "r3");
  EXPECT_EQ(toCore(sent).status, gateway::TrialStatus::Failed);
  idl::TrialResult unknown = sent;
  unknown.status(static_cast<idl::TrialStatus>(4));
  EXPECT_NE(check(unknown).find("TrialResult.status"), std::string::npos);
}

TEST(DdsConversions, AnOperatorsHoldCrossesTheWireAndAnUnknownOneIsRefused) {
  gateway::TrialResult stopped;
  stopped.status = gateway::TrialStatus::Aborted;
  stopped.operator_hold = gateway::OperatorHold::Stop;
  const idl::TrialResult sent = toIdl(stopped, 5, "r1");
  EXPECT_EQ(sent.operator_hold(), idl::OPERATOR_HOLD_STOP);
  EXPECT_EQ(toCore(sent).operator_hold, gateway::OperatorHold::Stop);
  EXPECT_EQ(toIdl(gateway::TrialResult{}, 6, "r1").operator_hold(), idl::OPERATOR_HOLD_NONE);
  idl::TrialResult unknown = sent;
  unknown.operator_hold(static_cast<idl::OperatorHold>(3));
  EXPECT_NE(check(unknown).find("TrialResult.operator_hold"), std::string::npos);
}

}  // namespace
}  // namespace undertow::dds
#endif
