#include "undertow/plant/ground_truth.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

namespace undertow::plant {

DynamicsSignature groundTruthSignature(const UnderwaterArmPlant& plant, const BaseGrid& grid,
                                       const Eigen::MatrixXd& q1, const Eigen::MatrixXd& q1d,
                                       const Eigen::MatrixXd& q1dd) {
  const int n = plant.joints();
  const int samples = grid.samples;
  if (samples < 2 || !(grid.dt > 0.0) || !std::isfinite(grid.dt)) {
    throw std::invalid_argument("groundTruthSignature: grid needs >= 2 samples and a positive dt");
  }
  auto check = [&](const Eigen::MatrixXd& x, const char* name) {
    if (x.rows() != n || x.cols() != samples) {
      throw std::invalid_argument(std::string("groundTruthSignature: ") + name + " is " + std::to_string(x.rows()) +
                                  " x " + std::to_string(x.cols()) + ", expected " + std::to_string(n) + " x " +
                                  std::to_string(samples) + " (joints x samples)");
    }
    if (!x.allFinite()) throw std::invalid_argument(std::string("groundTruthSignature: ") + name + " has non-finite entries");
  };
  check(q1, "q1");
  check(q1d, "q1d");
  check(q1dd, "q1dd");

  InverseDynamicsTerms no_coulomb;
  no_coulomb.coulomb = false;
  DynamicsSignature sig;
  sig.grid = grid;
  sig.f1.resize(n, samples);
  sig.f2.resize(n, samples);
  sig.f3.resize(n, samples);
  sig.f4.resize(n, samples);
  sig.condition_number = 1.0;
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(n);
  const auto& joints = plant.parameters().joints;
  for (int k = 0; k < samples; ++k) {
    const Eigen::VectorXd q = q1.col(k);
    const Eigen::VectorXd v = q1d.col(k);
    const Eigen::VectorXd acc = q1dd.col(k);
    const Eigen::VectorXd g0 = plant.inverseDynamicsCurrent(q, zero, zero, no_coulomb);
    const Eigen::VectorXd g1 = plant.inverseDynamicsCurrent(q, v, acc, no_coulomb);
    const Eigen::VectorXd g2 = plant.inverseDynamicsCurrent(q, 2.0 * v, 4.0 * acc, no_coulomb);
    const Eigen::VectorXd g1b = plant.inverseDynamicsCurrent(q, v, acc - v, no_coulomb);  // a = 1, b = 1
    const Eigen::VectorXd f3 = 0.5 * (g2 - 2.0 * g1 + g0);
    sig.f3.col(k) = f3;
    sig.f2.col(k) = g1 - g0 - f3;
    sig.f4.col(k) = g1 - g1b;
    Eigen::VectorXd f1 = g0;
    for (int j = 0; j < n; ++j) {
      const JointDrive& d = joints[static_cast<std::size_t>(j)];
      f1[j] += d.coulomb_friction * std::tanh(v[j] / d.coulomb_smoothing) / d.current_to_torque;
    }
    sig.f1.col(k) = f1;
  }
  return sig;
}

std::pair<Eigen::VectorXd, Eigen::VectorXd> coulombCurrentTerm(const UnderwaterArmPlant& plant) {
  const auto& joints = plant.parameters().joints;
  Eigen::VectorXd amplitude(plant.joints()), smoothing(plant.joints());
  for (int j = 0; j < plant.joints(); ++j) {
    const JointDrive& d = joints[static_cast<std::size_t>(j)];
    amplitude[j] = d.coulomb_friction / d.current_to_torque;
    smoothing[j] = d.coulomb_smoothing;
  }
  return {amplitude, smoothing};
}

Eigen::MatrixXd groundTruthCurrent(const UnderwaterArmPlant& plant, const MotionReference& reference) {
  Eigen::MatrixXd u(reference.q.rows(), reference.q.cols());
  for (Eigen::Index m = 0; m < reference.q.cols(); ++m) {
    u.col(m) = plant.inverseDynamicsCurrent(reference.q.col(m), reference.qd.col(m), reference.qdd.col(m));
  }
  return u;
}

Eigen::VectorXd currentFromSignature(const DynamicsSignature& s, int k, double a, double b) {
  if (k < 0 || k >= s.f1.cols()) throw std::out_of_range("currentFromSignature: sample index out of range");
  return s.f1.col(k) + a * s.f2.col(k) + a * a * s.f3.col(k) - a * a * a * b * s.f4.col(k);
}

}  // namespace undertow::plant
