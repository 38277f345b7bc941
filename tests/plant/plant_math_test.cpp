// The plant against common/math: the base path sampled by math agrees with the
// test's own closed-form path, and (S) end to end: the signature recovered (by
// math's solver) from the four basic motions' exact inverse-dynamics patterns
// synthesises the current of a new time scale r0 as mj_inverse computes it.
#include <cmath>
#include <cstdlib>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "base_path.hpp"
#include "undertow/math/arm_kinematics.hpp"
#include "undertow/math/cartesian_path.hpp"
#include "undertow/math/signature.hpp"
#include "undertow/math/time_scale.hpp"
#include "undertow/plant/ground_truth.hpp"
#include "undertow/plant/underwater_arm_plant.hpp"
#include "../support/test_support.hpp"

namespace undertow::plant {
namespace {

std::string configPath() {
  return undertow::test::sourcePath("config/arm/paper_arm.yaml");
}

undertow::JointPath mathBasePath(const UnderwaterArmPlant& plant) {
  ArmGeometry geometry;
  geometry.base = plant.parameters().base_position;
  return sampleJointPath(PaperPath(1.8), YawPitchPitchArm(geometry), paperGrid(0.0025, 1.8));
}

TEST(PlantWithMath, BasePathAgreesWithTheIndependentHelper) {
  const UnderwaterArmPlant plant = UnderwaterArmPlant::fromConfig(configPath());
  const undertow::JointPath m = mathBasePath(plant);
  const test::JointPath t = test::paperBasePath(m.grid.samples);
  EXPECT_LT((m.q - t.q).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_LT((m.qd - t.qd).cwiseAbs().maxCoeff(), 1e-10);
  EXPECT_LT((m.qdd - t.qdd).cwiseAbs().maxCoeff(), 1e-6);  // the helper differentiates J numerically
  // The MuJoCo tip follows the path (16) along math's inverse kinematics.
  for (int k = 0; k < m.grid.samples; k += 60) {
    const Eigen::Vector3d p = plant.tipPositionAt(m.q.col(k));
    EXPECT_LT((p - PaperPath(1.8).position(m.grid.time(k))).norm(), 1e-12) << "sample " << k;
  }
}

// y_i(t_k) = ID(q1, a_i q1', a_i^2 q1'' - a_i^3 b_i q1') is basic pattern i on the base grid.
Eigen::MatrixXd patternOnBaseGrid(const UnderwaterArmPlant& plant, const undertow::JointPath& path,
                                  const TimeScale& scale, const InverseDynamicsTerms& terms) {
  Eigen::MatrixXd y(path.joints(), path.grid.samples);
  for (int k = 0; k < path.grid.samples; ++k) {
    const double t = path.grid.time(k), a = 1.0 / scale.lambda(t), b = scale.dlambda(t);
    y.col(k) = plant.inverseDynamicsCurrent(path.q.col(k), a * path.qd.col(k),
                                            a * a * path.qdd.col(k) - a * a * a * b * path.qd.col(k), terms);
  }
  return y;
}

void checkStructure(const InverseDynamicsTerms& terms, double expected_relative, const char* label) {
  const UnderwaterArmPlant plant = UnderwaterArmPlant::fromConfig(configPath());
  const undertow::JointPath path = mathBasePath(plant);
  const std::vector<TimeScale> scales{TimeScale::uniform(1.0), TimeScale::uniform(3.0), TimeScale::uniform(1.5),
                                      TimeScale::polynomial({0.0, 1.0, 0.2})};
  std::vector<Eigen::MatrixXd> ys;
  for (const TimeScale& s : scales) ys.push_back(patternOnBaseGrid(plant, path, s, terms));
  const DynamicsSignature sig = recoverSignatureOnBaseGrid(scales, ys, path.grid);
  // A new speed pattern r0: lambda = 0.7 + 0.2 sin(2 t) + 0.15 t (faster than the base in places).
  Eigen::VectorXd lambda(path.grid.samples), dlambda(path.grid.samples);
  for (int k = 0; k < path.grid.samples; ++k) {
    const double t = path.grid.time(k);
    lambda[k] = 0.7 + 0.15 * t + 0.2 * std::sin(2.0 * t);
    dlambda[k] = 0.15 + 0.4 * std::cos(2.0 * t);
  }
  const Eigen::MatrixXd synth = synthesizeOnBaseGrid(sig, lambda, dlambda);
  double worst = 0.0, peak = 0.0;
  for (int k = 0; k < path.grid.samples; ++k) {
    const double a = 1.0 / lambda[k], b = dlambda[k];
    const Eigen::VectorXd truth = plant.inverseDynamicsCurrent(
        path.q.col(k), a * path.qd.col(k), a * a * path.qdd.col(k) - a * a * a * b * path.qd.col(k), terms);
    worst = std::max(worst, (synth.col(k) - truth).cwiseAbs().maxCoeff());
    peak = std::max(peak, truth.cwiseAbs().maxCoeff());
  }
  std::printf("(S) end to end [%s]: worst |synthesised - mj_inverse| %.3g A of peak %.3f A (relative %.3g), "
              "design condition %.1f\n",
              label, worst, peak, worst / peak, sig.condition_number);
  EXPECT_LT(worst / peak, expected_relative);
}

TEST(PlantWithMath, TimeScaleStructureEndToEndWithoutCoulomb) {
  InverseDynamicsTerms terms;
  terms.coulomb = false;
  checkStructure(terms, 1e-6, "water, no Coulomb");
}

// With the smooth Coulomb term the four uniform/polynomial patterns see
// tanh(a q1'/eps) at different a: near rest the polynomial fit cannot be exact.
// Measured, not a target: the bound documents the size (~Fc/c near the ends).
TEST(PlantWithMath, TimeScaleStructureEndToEndWithSmoothCoulomb) {
  checkStructure(InverseDynamicsTerms{}, 0.01, "full plant incl. Fc tanh(qd/eps)");
}

TEST(PlantWithMath, GroundTruthSignatureMatchesTheRecoveredOne) {
  const UnderwaterArmPlant plant = UnderwaterArmPlant::fromConfig(configPath());
  const undertow::JointPath path = mathBasePath(plant);
  InverseDynamicsTerms terms;
  terms.coulomb = false;
  const std::vector<TimeScale> scales{TimeScale::uniform(1.0), TimeScale::uniform(3.0), TimeScale::uniform(1.5),
                                      TimeScale::polynomial({0.0, 1.0, 0.2})};
  std::vector<Eigen::MatrixXd> ys;
  for (const TimeScale& s : scales) ys.push_back(patternOnBaseGrid(plant, path, s, terms));
  const DynamicsSignature recovered = recoverSignatureOnBaseGrid(scales, ys, path.grid);
  const DynamicsSignature truth = groundTruthSignature(plant, path.grid, path.q, path.qd, path.qdd);
  // The truth carries the Coulomb term in f1 at its base-motion value.
  Eigen::MatrixXd coulomb(3, path.grid.samples);
  for (int k = 0; k < path.grid.samples; ++k) {
    for (int j = 0; j < 3; ++j) {
      const JointDrive& d = plant.parameters().joints[static_cast<std::size_t>(j)];
      coulomb(j, k) = d.coulomb_friction * std::tanh(path.qd(j, k) / d.coulomb_smoothing) / d.current_to_torque;
    }
  }
  EXPECT_LT((recovered.f1 - (truth.f1 - coulomb)).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_LT((recovered.f2 - truth.f2).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_LT((recovered.f3 - truth.f3).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_LT((recovered.f4 - truth.f4).cwiseAbs().maxCoeff(), 1e-9);
}

}  // namespace
}  // namespace undertow::plant
