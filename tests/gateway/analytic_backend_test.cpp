// The analytic reference arm's backend (gateway/analytic_backend.hpp): its
// forward dynamics against the inverse dynamics it reports as the truth, its
// signature against that current, its configuration and its tip check.
#include <cmath>
#include <cstdio>

#include <gtest/gtest.h>

#include "undertow/config/node.hpp"
#include "undertow/gateway/analytic_backend.hpp"
#include "undertow/math/cartesian_path.hpp"
#include "undertow/math/signature.hpp"

namespace undertow::gateway {
namespace {

JointPath paperBase() {
  const PaperPath path;
  return sampleJointPath(path, YawPitchPitchArm(ArmGeometry{}), paperGrid(0.0025, path.duration()));
}

std::unique_ptr<HardwareBackend> activeBackend() {
  std::unique_ptr<HardwareBackend> b = createBackend("analytic");
  EXPECT_TRUE(b->configure(config::Node::loadString("analytic: {substeps: 4}", "<test>").child("analytic")))
      << b->lastError();
  EXPECT_TRUE(b->activate()) << b->lastError();
  return b;
}

// Open loop, the current of analyticArmCurrent along the base motion (each
// period's command the need at its middle, held): the arm follows the motion
// it was computed for, to the hold's and the integrator's error.
TEST(AnalyticBackend, ItsInverseDynamicsDrivesItAlongTheMotionOpenLoop) {
  const JointPath base = paperBase();
  const double period = 0.001;
  const int m = static_cast<int>(std::lround(base.grid.duration() / period));
  Eigen::MatrixXd q(3, m + 1), qd(3, m + 1), qdd(3, m + 1);
  for (int k = 0; k <= m; ++k) {
    const double t = std::min((k + 0.5) * period, base.grid.duration());
    const double x = t / base.grid.dt;
    const int i = std::min(static_cast<int>(x), base.grid.samples - 2);
    const double w = x - i;
    q.col(k) = (1 - w) * base.q.col(i) + w * base.q.col(i + 1);
    qd.col(k) = (1 - w) * base.qd.col(i) + w * base.qd.col(i + 1);
    qdd.col(k) = (1 - w) * base.qdd.col(i) + w * base.qdd.col(i + 1);
  }
  const Eigen::MatrixXd u = analyticArmCurrent(AnalyticBackendOptions{}, q, qd, qdd);
  auto b = activeBackend();
  ASSERT_TRUE(b->startTrial(base.q.col(0), period)) << b->lastError();
  JointMeasurement meas;
  meas.resize(3);
  double worst = 0.0;
  for (int k = 0; k < m; ++k) {
    ASSERT_TRUE(b->read(meas));
    const double t = k * period;
    const double x = t / base.grid.dt;
    const int i = std::min(static_cast<int>(x), base.grid.samples - 2);
    const double w = x - i;
    worst = std::max(worst, (meas.q - ((1 - w) * base.q.col(i) + w * base.q.col(i + 1))).cwiseAbs().maxCoeff());
    ASSERT_TRUE(b->write(u.col(k)));
  }
  std::printf("open-loop deviation from the base motion over 1.8 s: %.3g rad\n", worst);
  EXPECT_LT(worst, 5e-5);
  EXPECT_TRUE(meas.has_truth);
  EXPECT_EQ(meas.q_true, meas.q);
}

// At rest, the static current holds the arm where it is.
TEST(AnalyticBackend, TheStaticCurrentHoldsItAtRest) {
  const Eigen::Vector3d q0(0.3, -0.4, -1.1);
  const Eigen::MatrixXd zero = Eigen::MatrixXd::Zero(3, 1);
  const Eigen::VectorXd u = analyticArmCurrent(AnalyticBackendOptions{}, q0, zero, zero).col(0);
  auto b = activeBackend();
  ASSERT_TRUE(b->startTrial(q0, 0.001));
  JointMeasurement meas;
  meas.resize(3);
  for (int k = 0; k < 500; ++k) ASSERT_TRUE(b->write(u));
  ASSERT_TRUE(b->read(meas));
  EXPECT_LT((meas.q - Eigen::VectorXd(q0)).cwiseAbs().maxCoeff(), 1e-9);
  // and 0.1 A more on the shoulder moves it
  Eigen::VectorXd more = u;
  more[1] += 0.1;
  for (int k = 0; k < 100; ++k) ASSERT_TRUE(b->write(more));
  ASSERT_TRUE(b->read(meas));
  EXPECT_GT(std::abs(meas.q[1] - q0[1]), 1e-3);
}

// The signature reproduces the current at the base speed (lambda = 1:
// f1 + f2 + f3) and, Coulomb friction aside (tanh(q'/eps) depends on the
// speed where a joint's velocity is within a few eps of 0), at any other:
// the time-scale transformation is exact for this structure.
TEST(AnalyticBackend, ItsSignatureIsItsCurrentAtAnySpeed) {
  const JointPath base = paperBase();
  AnalyticBackendOptions o;
  const DynamicsSignature s = analyticArmSignature(o, base);
  EXPECT_LT((s.f1 + s.f2 + s.f3 - analyticArmCurrent(o, base.q, base.qd, base.qdd)).cwiseAbs().maxCoeff(), 1e-12);
  o.arm.coulomb.setZero();
  const DynamicsSignature smooth = analyticArmSignature(o, base);
  for (const double lambda : {0.3, 2.0}) {  // q' = q1' / lambda, q'' = q1'' / lambda^2
    const double a = 1.0 / lambda;
    const Eigen::MatrixXd need = analyticArmCurrent(o, base.q, a * base.qd, a * a * base.qdd);
    EXPECT_LT((smooth.f1 + a * smooth.f2 + a * a * smooth.f3 - need).cwiseAbs().maxCoeff(), 1e-12) << lambda;
  }
}

TEST(AnalyticBackend, RefusesBadConfigurationNamingTheKey) {
  const std::pair<const char*, const char*> cases[] = {
      {"analytic: {substeps: 0}", "substeps"},
      {"analytic: {current_to_torque_Nm_per_A: [1, -1, 1]}", "current_to_torque_Nm_per_A"},
      {"analytic: {coulomb_smoothing_rad_s: 0}", "coulomb_smoothing_rad_s"},
      {"analytic: {subtseps: 4}", "subtseps"}};
  for (const auto& [yaml, key] : cases) {
    std::unique_ptr<HardwareBackend> b = createBackend("analytic");
    EXPECT_FALSE(b->configure(config::Node::loadString(yaml, "<test>").child("analytic"))) << yaml;
    EXPECT_NE(b->lastError().find(key), std::string::npos) << yaml << ": " << b->lastError();
  }
}

TEST(AnalyticBackend, ChecksTheCampaignPathAgainstItsOwnKinematics) {
  const JointPath base = paperBase();
  const YawPitchPitchArm arm{ArmGeometry{}};
  Eigen::MatrixXd p(3, base.grid.samples);
  for (int k = 0; k < base.grid.samples; ++k) p.col(k) = arm.forward(base.q.col(k));
  const AnalyticBackend b;
  EXPECT_LT(b.checkArmModel(base.q, p, {}, base.grid.dt).position_m, 1e-12);
  p.row(2).array() += 0.002;  // a 2 mm base error
  try {
    b.checkArmModel(base.q, p, {}, base.grid.dt);
    ADD_FAILURE() << "a 2 mm base error passed";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("arm model mismatch"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace undertow::gateway
