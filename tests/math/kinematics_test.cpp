// Kinematics, paths and the sampled joint path against independent references
// (round trips, finite differences, the damped least-squares solver).
#include <cmath>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include <Eigen/Dense>

#include "undertow/math/arm_kinematics.hpp"
#include "undertow/math/cartesian_path.hpp"

namespace undertow {
namespace {

Eigen::Vector3d randomConfiguration(std::mt19937& gen) {
  std::uniform_real_distribution<double> yaw(-1.2, 1.2), q2(-0.3, 1.2), q3(-2.6, -0.4);
  return {yaw(gen), q2(gen), q3(gen)};
}

TEST(ArmKinematics, ForwardMatchesConventionAtKnownPoses) {
  const YawPitchPitchArm arm;
  // stretched horizontally along +x
  Eigen::Vector3d p = arm.forward(Eigen::Vector3d(0, 0, 0));
  EXPECT_NEAR(p.x(), 0.12 + 0.416, 1e-15);
  EXPECT_NEAR(p.y(), 0.0, 1e-15);
  EXPECT_NEAR(p.z(), 0.472 + 0.328, 1e-15);
  // positive q2 lifts: upper arm vertical, forearm folded back horizontal
  p = arm.forward(Eigen::Vector3d(M_PI / 2, M_PI / 2, -M_PI / 2));
  EXPECT_NEAR(p.x(), 0.12, 1e-15);
  EXPECT_NEAR(p.y(), 0.200, 1e-15);
  EXPECT_NEAR(p.z(), 0.8 + 0.216, 1e-15);
}

TEST(ArmKinematics, RoundTripAlongThePaperPathBelowNanometre) {
  const YawPitchPitchArm arm;
  const PaperPath path;
  double worst_p = 0.0, worst_q = 0.0;
  for (int k = 0; k <= 7200; ++k) {
    const double t = path.duration() * k / 7200.0;
    const Eigen::Vector3d p = path.position(t);
    const Eigen::Vector3d q = arm.inverse(p);
    worst_p = std::max(worst_p, (arm.forward(q) - p).norm());
    worst_q = std::max(worst_q, (arm.inverse(arm.forward(q)) - q).norm());
    EXPECT_LT(q[2], -1.0);  // elbow up, away from the stretched singularity
    EXPECT_GT(q[2], -2.2);  // away from folded
    EXPECT_GT(arm.manipulability(q), 0.4);
  }
  EXPECT_LT(worst_p, 1e-9);
  EXPECT_LT(worst_q, 1e-9);
}

TEST(ArmKinematics, ElbowDownBranchRoundTrips) {
  ArmGeometry g;
  g.elbow_up = false;
  const YawPitchPitchArm arm(g);
  const PaperPath path;
  for (int k = 0; k <= 100; ++k) {
    const Eigen::Vector3d p = path.position(path.duration() * k / 100.0);
    const Eigen::Vector3d q = arm.inverse(p);
    EXPECT_GT(q[2], 0.0);
    EXPECT_LT((arm.forward(q) - p).norm(), 1e-12);
  }
}

TEST(ArmKinematics, UnreachableTargetsGiveClearErrors) {
  const YawPitchPitchArm arm;
  try {
    arm.inverse(Eigen::Vector3d(1.0, 0.0, 0.8));
    FAIL() << "expected domain_error";
  } catch (const std::domain_error& e) {
    EXPECT_NE(std::string(e.what()).find("unreachable"), std::string::npos) << e.what();
  }
  EXPECT_THROW(arm.inverse(Eigen::Vector3d(0.12, 0.0, 0.8 + 0.3)), std::domain_error);  // on the yaw axis
  EXPECT_THROW(arm.inverse(Eigen::Vector3d(0.12, 0.0, 0.8 + 0.005)), std::domain_error);  // inside inner limit
  EXPECT_THROW(arm.inverse(Eigen::Vector3d(NAN, 0.0, 0.8)), std::domain_error);
  ArmGeometry bad;
  bad.l2 = -1.0;
  EXPECT_THROW(YawPitchPitchArm{bad}, std::invalid_argument);
}

TEST(ArmKinematics, JacobianMatchesCentralDifferences) {
  const YawPitchPitchArm arm;
  std::mt19937 gen(7);
  const double h = 1e-6;
  for (int trial = 0; trial < 50; ++trial) {
    const Eigen::Vector3d q = randomConfiguration(gen);
    const Eigen::Matrix3d j = arm.jacobian(q);
    for (int c = 0; c < 3; ++c) {
      const Eigen::Vector3d dq = h * Eigen::Vector3d::Unit(c);
      const Eigen::Vector3d fd = (arm.forward(q + dq) - arm.forward(q - dq)) / (2 * h);
      EXPECT_LT((j.col(c) - fd).norm(), 1e-9);
    }
  }
}

TEST(ArmKinematics, JacobianDotMatchesDifferenceOfJacobians) {
  const YawPitchPitchArm arm;
  std::mt19937 gen(11);
  std::uniform_real_distribution<double> rate(-2.0, 2.0);
  const double h = 1e-6;
  for (int trial = 0; trial < 50; ++trial) {
    const Eigen::Vector3d q = randomConfiguration(gen);
    const Eigen::Vector3d qd(rate(gen), rate(gen), rate(gen));
    const Eigen::Vector3d fd = (arm.jacobian(q + h * qd) - arm.jacobian(q - h * qd)) / (2 * h) * qd;
    EXPECT_LT((arm.jacobianDotTimesVelocity(q, qd) - fd).norm(), 1e-8);
  }
}

TEST(ArmKinematics, DampedLeastSquaresAgreesWithClosedForm) {
  const YawPitchPitchArm arm;
  const PaperPath path;
  const DampedLeastSquaresIk ik(
      [&](const Eigen::VectorXd& q) -> Eigen::VectorXd { return arm.forward(q); },
      [&](const Eigen::VectorXd& q) -> Eigen::MatrixXd { return arm.jacobian(q); });
  Eigen::VectorXd q = Eigen::Vector3d(0.0, 0.5, -1.5);  // elbow-up seed, not on the path
  double worst = 0.0;
  for (int k = 0; k <= 90; ++k) {
    const Eigen::Vector3d p = path.position(path.duration() * k / 90.0);
    const auto result = ik.solve(p, q);
    ASSERT_TRUE(result.converged) << "sample " << k << " residual " << result.residual;
    worst = std::max(worst, (result.q - arm.inverse(p)).cwiseAbs().maxCoeff());
    q = result.q;
  }
  EXPECT_LT(worst, 1e-9);
  // a target out of reach does not converge and says so
  const auto far = ik.solve(Eigen::Vector3d(2.0, 0.0, 0.8), q);
  EXPECT_FALSE(far.converged);
  EXPECT_GT(far.residual, 1.0);
  EXPECT_THROW(ik.solve(Eigen::Vector2d(0.0, 0.0), q), std::invalid_argument);
}

// ---------------------------------------------------------------- paths

// fourth-order central difference of a vector function
template <class F>
Eigen::Vector3d derivative(F f, double t, double h) {
  return (-f(t + 2 * h) + 8 * f(t + h) - 8 * f(t - h) + f(t - 2 * h)) / (12 * h);
}

TEST(PaperPath, EndpointsAndRest) {
  const PaperPath path;
  EXPECT_DOUBLE_EQ(path.duration(), 1.8);
  EXPECT_LT((path.position(0.0) - Eigen::Vector3d(0.35, -0.25, 0.75)).norm(), 1e-15);
  EXPECT_LT((path.position(1.8) - Eigen::Vector3d(0.35, 0.25, 0.75)).norm(), 1e-15);
  EXPECT_LT(path.velocity(0.0).norm() + path.velocity(1.8).norm(), 1e-15);
  EXPECT_LT(path.acceleration(0.0).norm() + path.acceleration(1.8).norm(), 1e-12);
  EXPECT_THROW(path.position(1.9), std::out_of_range);
  EXPECT_THROW(PaperPath(-1.0), std::invalid_argument);
}

TEST(PaperPath, AnalyticDerivativesMatchFiniteDifferences) {
  const PaperPath path;
  const double h = 1e-4;
  for (int k = 1; k < 60; ++k) {
    const double t = 0.03 * k;
    EXPECT_LT((path.velocity(t) - derivative([&](double s) { return path.position(s); }, t, h)).norm(), 1e-10);
    EXPECT_LT((path.acceleration(t) - derivative([&](double s) { return path.velocity(s); }, t, h)).norm(), 1e-9);
    EXPECT_LT((path.jerk(t) - derivative([&](double s) { return path.acceleration(s); }, t, h)).norm(), 1e-8);
  }
}

TEST(PolylinePath, VisitsWaypointsAtRestWithConsistentDerivatives) {
  const std::vector<Eigen::Vector3d> w{{0.35, -0.2, 0.75}, {0.35, 0.0, 0.70}, {0.30, 0.2, 0.75}};
  const PolylinePath path(w, 2.0);
  for (int i = 0; i < 3; ++i) {
    const double t = path.waypointTime(i);
    EXPECT_LT((path.position(t) - w[static_cast<std::size_t>(i)]).norm(), 1e-15);
    EXPECT_LT(path.velocity(t).norm(), 1e-12);
    EXPECT_LT(path.acceleration(t).norm(), 1e-9);
  }
  EXPECT_NEAR((path.waypointTime(1) - path.waypointTime(0)) / (path.waypointTime(2) - path.waypointTime(1)),
              (w[1] - w[0]).norm() / (w[2] - w[1]).norm(), 1e-12);
  const double h = 1e-5;
  for (int k = 1; k < 40; ++k) {
    const double t = 0.05 * k + 0.0123;
    if (std::abs(t - path.waypointTime(1)) < 4 * h) continue;
    EXPECT_LT((path.velocity(t) - derivative([&](double s) { return path.position(s); }, t, h)).norm(), 1e-9);
    EXPECT_LT((path.acceleration(t) - derivative([&](double s) { return path.velocity(s); }, t, h)).norm(), 1e-8);
    EXPECT_LT((path.jerk(t) - derivative([&](double s) { return path.acceleration(s); }, t, h)).norm(), 1e-6);
  }
  EXPECT_THROW(PolylinePath({w[0]}, 1.0), std::invalid_argument);
  EXPECT_THROW(PolylinePath({w[0], w[0]}, 1.0), std::invalid_argument);
  EXPECT_THROW(PolylinePath(w, 0.0), std::invalid_argument);
}

// Joint-space waypoints: at rest on each waypoint at the times the largest
// joint displacement gives, derivatives consistent with q (differences of the
// samples), and bad input refused.
TEST(JointWaypointPath, VisitsWaypointsAtRestWithConsistentDerivatives) {
  const std::vector<Eigen::VectorXd> w{Eigen::Vector4d(-0.3, -0.7, -0.5, 0.0), Eigen::Vector4d(0.1, -0.5, -0.8, 0.4),
                                       Eigen::Vector4d(0.4, -0.75, -0.45, 0.2)};
  const BaseGrid grid = paperGrid(0.0025, 1.8);
  const JointPath p = sampleJointWaypointPath(w, 1.8, grid);
  ASSERT_EQ(p.joints(), 4);
  // segment durations proportional to the largest displacement: 0.4 and 0.35 rad -> 0.96 s, 0.84 s
  const int stop = 384;
  for (const auto& [k, i] : std::vector<std::pair<int, int>>{{0, 0}, {stop, 1}, {grid.samples - 1, 2}}) {
    EXPECT_LT((p.q.col(k) - w[static_cast<std::size_t>(i)]).cwiseAbs().maxCoeff(), 1e-12) << k;
    EXPECT_LT(p.qd.col(k).cwiseAbs().maxCoeff(), 1e-9) << k;
    EXPECT_LT(p.qdd.col(k).cwiseAbs().maxCoeff(), 1e-6) << k;
  }
  // central differences of the samples (O(dt^2) ~ 1e-4 relative)
  for (int k = 1; k + 1 < grid.samples; ++k) {
    if (std::abs(k - stop) <= 1) continue;
    const Eigen::VectorXd v = (p.q.col(k + 1) - p.q.col(k - 1)) / (2 * grid.dt);
    const Eigen::VectorXd a = (p.qd.col(k + 1) - p.qd.col(k - 1)) / (2 * grid.dt);
    EXPECT_LT((v - p.qd.col(k)).cwiseAbs().maxCoeff(), 2e-4) << k;
    EXPECT_LT((a - p.qdd.col(k)).cwiseAbs().maxCoeff(), 2e-2) << k;
  }
  // a straight line in joint space: every sample is on the segment of its time
  for (int k = 0; k <= stop; ++k) {
    const Eigen::VectorXd d = p.q.col(k) - w[0], seg = w[1] - w[0];
    EXPECT_LT((d - seg * (d.dot(seg) / seg.squaredNorm())).norm(), 1e-12) << k;
  }
  EXPECT_THROW(sampleJointWaypointPath({w[0]}, 1.8, grid), std::invalid_argument);
  EXPECT_THROW(sampleJointWaypointPath({w[0], w[0]}, 1.8, grid), std::invalid_argument);
  EXPECT_THROW(sampleJointWaypointPath({w[0], Eigen::Vector3d(0, 0, 0)}, 1.8, grid), std::invalid_argument);
  EXPECT_THROW(sampleJointWaypointPath(w, 1.0, grid), std::invalid_argument);
  EXPECT_THROW(sampleJointWaypointPath(w, 0.0, grid), std::invalid_argument);
}

TEST(PaperGrid, HasThePapersSamples) {
  const BaseGrid g = paperGrid();
  EXPECT_EQ(g.samples, 721);
  EXPECT_NEAR(g.duration(), 1.8, 1e-15);
  EXPECT_EQ(paperGrid(0.001).samples, 1801);
  EXPECT_THROW(paperGrid(0.0007), std::invalid_argument);
  EXPECT_THROW(paperGrid(0.0), std::invalid_argument);
}

// Sixth-order central differences of the closed-form IK: an independent
// reference for the sampled q1', q1'' (which use J^-1 and Jdot).
void expectDerivativesMatchIk(const CartesianPath& path, const std::vector<double>& corners) {
  const YawPitchPitchArm arm;
  const JointPath jp = sampleJointPath(path, arm, paperGrid());
  ASSERT_EQ(jp.q.cols(), 721);
  auto ik = [&](double t) { return arm.inverse(path.position(t)); };
  const double h = 2e-3;
  double worst_v = 0.0, worst_a = 0.0;
  int checked = 0;
  for (int k = 4; k < 721 - 4; k += 7) {
    const double t = jp.grid.time(k);
    bool near_corner = false;
    for (double c : corners) near_corner = near_corner || std::abs(t - c) < 3.5 * h;
    if (near_corner) continue;
    ++checked;
    const Eigen::Vector3d q_m3 = ik(t - 3 * h), q_m2 = ik(t - 2 * h), q_m1 = ik(t - h), q0 = ik(t),
                          q_p1 = ik(t + h), q_p2 = ik(t + 2 * h), q_p3 = ik(t + 3 * h);
    const Eigen::Vector3d v = (-q_m3 + 9 * q_m2 - 45 * q_m1 + 45 * q_p1 - 9 * q_p2 + q_p3) / (60 * h);
    const Eigen::Vector3d a =
        (2 * q_m3 - 27 * q_m2 + 270 * q_m1 - 490 * q0 + 270 * q_p1 - 27 * q_p2 + 2 * q_p3) / (180 * h * h);
    EXPECT_LT((jp.q.col(k) - q0).norm(), 1e-15);
    worst_v = std::max(worst_v, (jp.qd.col(k) - v).cwiseAbs().maxCoeff());
    worst_a = std::max(worst_a, (jp.qdd.col(k) - a).cwiseAbs().maxCoeff());
  }
  EXPECT_GT(checked, 90);
  EXPECT_LT(worst_v, 1e-8);
  EXPECT_LT(worst_a, 1e-6);
  // at rest at both ends
  EXPECT_LT(jp.qd.col(0).norm() + jp.qd.col(720).norm(), 1e-12);
}

TEST(SampleJointPath, DerivativesMatchHighOrderDifferencesOfIk) {
  expectDerivativesMatchIk(PaperPath(), {});  // |q1'| up to 2.9 rad/s, |q1''| up to 11 rad/s^2
  const PolylinePath poly({{0.35, -0.2, 0.75}, {0.33, 0.0, 0.70}, {0.30, 0.2, 0.78}}, 1.8);
  expectDerivativesMatchIk(poly, {poly.waypointTime(1)});
}

TEST(SampleJointPath, RejectsMismatchedGridAndUnreachablePaths) {
  const YawPitchPitchArm arm;
  const PaperPath path;
  EXPECT_THROW(sampleJointPath(path, arm, paperGrid(0.0025, 2.0)), std::invalid_argument);
  const PolylinePath far({{0.35, 0.0, 0.75}, {1.5, 0.0, 0.75}}, 1.8);
  try {
    sampleJointPath(far, arm, paperGrid());
    FAIL();
  } catch (const std::domain_error& e) {
    EXPECT_NE(std::string(e.what()).find("at t = "), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace undertow
