#pragma once
// A closed-form 2-joint test plant along a rest-to-rest joint path, for the
// planner tests: planar two-link inertia with Coriolis, quadratic drag,
// viscous and Coulomb friction and gravity,
//
//   u = M(q) qdd + C(q, qd) + D |qd| o qd + B qd + H sgn(qd) + g(q)
//   M = [[m1 + m2 + 2 c cos q2, m2 + c cos q2], [m2 + c cos q2, m2]]
//   C = [-c sin q2 (2 qd1 qd2 + qd2^2),  c sin q2 qd1^2]
//   g = [G1 cos q1 + G2 cos(q1 + q2),  G2 cos(q1 + q2)]
//
// and its signature (docs/maths.md section 2): f1 = g + H sgn(q1'),
// f2 = B q1', f3 = M q1'' + C(q1, q1') + D |q1'| o q1', f4 = M q1'.

#include <cmath>

#include <Eigen/Core>

#include "undertow/math/dynamics_signature.hpp"

namespace undertow::planner_test {

struct TwoLinkModel {
  double m1 = 0.6, m2 = 0.25, c = 0.12;
  double G1 = 0.0, G2 = 0.0;
  Eigen::Vector2d B{0.0, 0.0}, D{0.0, 0.0}, H{0.0, 0.0};

  Eigen::Vector2d inverseDynamics(const Eigen::Vector2d& q, const Eigen::Vector2d& qd,
                                  const Eigen::Vector2d& qdd) const {
    const double c2 = std::cos(q(1)), s2 = std::sin(q(1));
    Eigen::Matrix2d M;
    M << m1 + m2 + 2 * c * c2, m2 + c * c2, m2 + c * c2, m2;
    Eigen::Vector2d C(-c * s2 * (2 * qd(0) * qd(1) + qd(1) * qd(1)), c * s2 * qd(0) * qd(0));
    Eigen::Vector2d g(G1 * std::cos(q(0)) + G2 * std::cos(q(0) + q(1)), G2 * std::cos(q(0) + q(1)));
    Eigen::Vector2d u = M * qdd + C + g;
    for (int j = 0; j < 2; ++j) {
      const double sg = qd(j) > 0 ? 1.0 : (qd(j) < 0 ? -1.0 : 0.0);
      u(j) += D(j) * std::abs(qd(j)) * qd(j) + B(j) * qd(j) + H(j) * sg;
    }
    return u;
  }
};

/// Rest-to-rest joint path q = q0 + delta s(t/T1).
struct JointMotion {
  Eigen::MatrixXd q, qd, qdd;
};

enum class Profile { Quintic, Cosine };

inline JointMotion restToRest(const BaseGrid& grid, const Eigen::Vector2d& q0,
                              const Eigen::Vector2d& delta, Profile profile) {
  const double T = grid.duration();
  const int N = grid.samples;
  JointMotion m{Eigen::MatrixXd(2, N), Eigen::MatrixXd(2, N), Eigen::MatrixXd(2, N)};
  for (int k = 0; k < N; ++k) {
    const double tau = std::min(1.0, grid.time(k) / T);
    double s, sd, sdd;
    if (profile == Profile::Quintic) {
      s = tau * tau * tau * (10 - 15 * tau + 6 * tau * tau);
      sd = 30 * tau * tau * (1 - tau) * (1 - tau) / T;
      sdd = 60 * tau * (1 - tau) * (1 - 2 * tau) / (T * T);
    } else {
      const double pi = 3.14159265358979323846;
      s = 0.5 * (1 - std::cos(pi * tau));
      sd = 0.5 * pi * std::sin(pi * tau) / T;
      sdd = 0.5 * pi * pi * std::cos(pi * tau) / (T * T);
      if (k == 0 || k == N - 1) sd = 0.0;  // exact rest at both ends
    }
    m.q.col(k) = q0 + delta * s;
    m.qd.col(k) = delta * sd;
    m.qdd.col(k) = delta * sdd;
  }
  return m;
}

inline DynamicsSignature signatureOf(const TwoLinkModel& model, const BaseGrid& grid,
                                     const JointMotion& m) {
  DynamicsSignature sig;
  sig.grid = grid;
  const int N = grid.samples;
  sig.f1.resize(2, N);
  sig.f2.resize(2, N);
  sig.f3.resize(2, N);
  sig.f4.resize(2, N);
  TwoLinkModel body = model;  // moving-body part only
  body.G1 = body.G2 = 0.0;
  body.B.setZero();
  body.H.setZero();
  TwoLinkModel inertial = body;
  inertial.D.setZero();
  for (int k = 0; k < N; ++k) {
    const Eigen::Vector2d q = m.q.col(k), qd = m.qd.col(k), qdd = m.qdd.col(k);
    const Eigen::Vector2d zero = Eigen::Vector2d::Zero();
    sig.f1.col(k) = model.inverseDynamics(q, qd, zero) - body.inverseDynamics(q, qd, zero) -
                    model.B.cwiseProduct(qd);
    sig.f2.col(k) = model.B.cwiseProduct(qd);
    sig.f3.col(k) = body.inverseDynamics(q, qd, qdd);
    sig.f4.col(k) = inertial.inverseDynamics(q, zero, qd);  // M(q) q1'
  }
  return sig;
}

}  // namespace undertow::planner_test

namespace undertow::planner_test {

/// A path that moves through (q1' > 0 everywhere, no rest point), so f4 is
/// bounded away from 0 and lambda' stays bounded: both solvers converge to
/// the same continuous optimum on it. q = q0 + delta (tau + 0.04 sin(2 pi tau)).
inline JointMotion movingThrough(const BaseGrid& grid, const Eigen::Vector2d& q0,
                                 const Eigen::Vector2d& delta) {
  const double T = grid.duration();
  const int N = grid.samples;
  const double pi = 3.14159265358979323846;
  JointMotion m{Eigen::MatrixXd(2, N), Eigen::MatrixXd(2, N), Eigen::MatrixXd(2, N)};
  for (int k = 0; k < N; ++k) {
    const double tau = grid.time(k) / T;
    const double s = tau + 0.04 * std::sin(2 * pi * tau);
    const double sd = (1 + 0.08 * pi * std::cos(2 * pi * tau)) / T;
    const double sdd = -0.16 * pi * pi * std::sin(2 * pi * tau) / (T * T);
    m.q.col(k) = q0 + delta * s;
    m.qd.col(k) = delta * sd;
    m.qdd.col(k) = delta * sdd;
  }
  return m;
}

}  // namespace undertow::planner_test
