// The analytic plant against independent references: Lagrangian identities
// computed by finite differences of its own mass matrix and potential energy.
#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include <Eigen/Dense>

#include "undertow/math/reference_arm_dynamics.hpp"

namespace undertow {
namespace {

Eigen::Vector3d randomVector(std::mt19937& gen, double lo, double hi) {
  std::uniform_real_distribution<double> d(lo, hi);
  return {d(gen), d(gen), d(gen)};
}

TEST(ReferenceArmDynamics, MassMatrixIsSymmetricPositiveDefinite) {
  const ReferenceArmDynamics model;
  std::mt19937 gen(3);
  for (int i = 0; i < 20; ++i) {
    const Eigen::Vector3d q = randomVector(gen, -1.0, 1.0) + Eigen::Vector3d(0, 0.3, -1.5);
    const Eigen::Matrix3d M = model.massMatrix(q);
    EXPECT_LT((M - M.transpose()).cwiseAbs().maxCoeff(), 1e-12 * M.cwiseAbs().maxCoeff());
    EXPECT_GT(Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(M).eigenvalues().minCoeff(), 0.0);
  }
}

// Without drag the velocity terms are the Christoffel terms of M(q):
//   c_i = sum_jk (dM_ij/dq_k - 1/2 dM_jk/dq_i) qd_j qd_k.
// With anisotropic added mass the Kirchhoff force is not a pure Christoffel
// term, so the identity is checked with isotropic added mass (an extra mass
// ma on each link plus the added rotational inertia).
TEST(ReferenceArmDynamics, VelocityTermsAreTheChristoffelTermsOfTheMassMatrix) {
  ReferenceArmParameters p;
  p.drag_axial = p.drag_transverse = 0.0;
  p.added_mass_axial = p.added_mass_transverse = 1.0;
  const ReferenceArmDynamics model(p);
  std::mt19937 gen(5);
  const double h = 1e-6;
  for (int trial = 0; trial < 20; ++trial) {
    const Eigen::Vector3d q = randomVector(gen, -1.0, 1.0) + Eigen::Vector3d(0, 0.3, -1.5);
    const Eigen::Vector3d qd = randomVector(gen, -2.0, 2.0);
    std::array<Eigen::Matrix3d, 3> dM;
    for (int k = 0; k < 3; ++k) {
      const Eigen::Vector3d e = h * Eigen::Vector3d::Unit(k);
      dM[static_cast<std::size_t>(k)] = (model.massMatrix(q + e) - model.massMatrix(q - e)) / (2 * h);
    }
    Eigen::Vector3d c = Eigen::Vector3d::Zero();
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j)
        for (int k = 0; k < 3; ++k)
          c[i] += (dM[static_cast<std::size_t>(k)](i, j) - 0.5 * dM[static_cast<std::size_t>(i)](j, k)) * qd[j] * qd[k];
    EXPECT_LT((model.bodyForces(q, qd, Eigen::Vector3d::Zero()) - c).norm(), 1e-7);
  }
}

TEST(ReferenceArmDynamics, StaticLoadIsTheGradientOfNetPotentialEnergy) {
  const ReferenceArmDynamics model;
  const auto& p = model.parameters();
  const auto& g = p.geometry;
  // net potential: (m - rho V) g z_centre for links 2 and 3
  auto potential = [&](const Eigen::Vector3d& q) {
    const double z2 = g.l1 + 0.5 * g.l2 * std::sin(q[1]);
    const double z3 = g.l1 + g.l2 * std::sin(q[1]) + 0.5 * g.l3 * std::sin(q[1] + q[2]);
    const double w2 = p.width * p.width * p.fluid_density;
    return p.gravity * ((p.mass[1] - w2 * g.l2) * z2 + (p.mass[2] - w2 * g.l3) * z3);
  };
  std::mt19937 gen(9);
  const double h = 1e-6;
  for (int trial = 0; trial < 20; ++trial) {
    const Eigen::Vector3d q = randomVector(gen, -1.0, 1.0);
    Eigen::Vector3d grad;
    for (int k = 0; k < 3; ++k) {
      const Eigen::Vector3d e = h * Eigen::Vector3d::Unit(k);
      grad[k] = (potential(q + e) - potential(q - e)) / (2 * h);
    }
    EXPECT_LT((model.staticLoad(q) - grad).norm(), 1e-7);
  }
}

TEST(ReferenceArmDynamics, TermsScaleWithTheRightPowerOfSpeed) {
  const ReferenceArmDynamics model;
  std::mt19937 gen(13);
  for (int trial = 0; trial < 20; ++trial) {
    const Eigen::Vector3d q = randomVector(gen, -1.0, 1.0) + Eigen::Vector3d(0, 0.3, -1.5);
    const Eigen::Vector3d qd = randomVector(gen, -2.0, 2.0), qdd = randomVector(gen, -5.0, 5.0);
    const double c = 1.7;
    const Eigen::Vector3d body = model.bodyForces(q, qd, qdd);
    EXPECT_LT((model.bodyForces(q, c * qd, c * c * qdd) - c * c * body).norm(), 1e-12 * (1 + body.norm()));
    // drag dissipates
    const Eigen::Vector3d drag = model.bodyForces(q, qd, Eigen::Vector3d::Zero()) -
                                 [&] {
                                   ReferenceArmParameters p = model.parameters();
                                   p.drag_axial = p.drag_transverse = 0.0;
                                   return ReferenceArmDynamics(p).bodyForces(q, qd, Eigen::Vector3d::Zero());
                                 }();
    EXPECT_GT(drag.dot(qd), 0.0);
  }
  // exact sign with sgn(0) = 0
  const Eigen::Vector3d f = model.friction(Eigen::Vector3d(0.0, -1e-300, 2.0));
  const auto& p = model.parameters();
  EXPECT_EQ(f[0], 0.0);
  EXPECT_DOUBLE_EQ(f[1], -p.coulomb[1] - p.viscous[1] * 1e-300);
  EXPECT_DOUBLE_EQ(f[2], p.coulomb[2] + 2.0 * p.viscous[2]);
}

}  // namespace
}  // namespace undertow
